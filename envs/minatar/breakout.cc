#include "envs/minatar/breakout.h"

#include <algorithm>

#include "core/serialize.h"

namespace qwr::envs {
namespace {

constexpr int kDx[4] = {-1, 1, 1, -1};
constexpr int kDy[4] = {-1, -1, 1, 1};
constexpr int kFlipX[4] = {1, 0, 3, 2};
constexpr int kFlipY[4] = {3, 2, 1, 0};
constexpr int kFlipBoth[4] = {2, 3, 0, 1};

void FillBricks(Breakout::State& s) {
  for (int row = 1; row <= 3; ++row) s.bricks[row].fill(1);
}

}  // namespace

EnvSpec Breakout::Spec(const MinAtarOptions& options) {
  return MinAtarSpec("Breakout", 4, options);
}

Breakout::Breakout(MinAtarOptions options) : MinAtarEnv(Spec(options), options) {}

void Breakout::GameReset() {
  state_ = State{};
  state_.ball_y = 3;
  if (rng().UniformInt(2) == 0) {
    state_.ball_x = 0;
    state_.ball_dir = 2;
  } else {
    state_.ball_x = 9;
    state_.ball_dir = 3;
  }
  state_.pos = 4;
  FillBricks(state_);
  state_.strike = false;
  state_.last_x = state_.ball_x;
  state_.last_y = state_.ball_y;
}

std::pair<double, bool> Breakout::GameStep(int action) {
  State& s = state_;
  double reward = 0.0;
  bool terminal = false;
  if (action == kLeft) s.pos = std::max(0, s.pos - 1);
  if (action == kRight) s.pos = std::min(9, s.pos + 1);

  // move the ball, reflecting off the side walls first
  s.last_x = s.ball_x;
  s.last_y = s.ball_y;
  int new_x = s.ball_x + kDx[s.ball_dir];
  int new_y = s.ball_y + kDy[s.ball_dir];
  bool strike_toggle = false;
  if (new_x < 0 || new_x > 9) {
    new_x = std::clamp(new_x, 0, 9);
    s.ball_dir = kFlipX[s.ball_dir];
  }
  if (new_y < 0) {
    new_y = 0;
    s.ball_dir = kFlipY[s.ball_dir];
  } else if (s.bricks[new_y][new_x] != 0) {
    // a strike right after a strike passes into the brick without breaking it (the original)
    strike_toggle = true;
    if (!s.strike) {
      reward += 1.0;
      s.strike = true;
      s.bricks[new_y][new_x] = 0;
      new_y = s.last_y;
      s.ball_dir = kFlipY[s.ball_dir];
    }
  } else if (new_y == 9) {
    bool any_brick = false;
    for (const auto& row : s.bricks) {
      for (uint8_t b : row) any_brick = any_brick || b != 0;
    }
    if (!any_brick) FillBricks(s);
    if (s.ball_x == s.pos) {
      s.ball_dir = kFlipY[s.ball_dir];
      new_y = s.last_y;
    } else if (new_x == s.pos) {
      s.ball_dir = kFlipBoth[s.ball_dir];
      new_y = s.last_y;
    } else {
      terminal = true;
    }
  }
  if (!strike_toggle) s.strike = false;
  s.ball_x = new_x;
  s.ball_y = new_y;
  return {reward, terminal};
}

void Breakout::Render() {
  const State& s = state_;
  Mark(/*channel=*/0, /*row=*/9, s.pos);
  Mark(/*channel=*/1, s.ball_y, s.ball_x);
  Mark(/*channel=*/2, s.last_y, s.last_x);
  for (int row = 0; row < 10; ++row) {
    for (int col = 0; col < 10; ++col) {
      if (s.bricks[row][col] != 0) Mark(/*channel=*/3, row, col);
    }
  }
}

void Breakout::SaveGame(core::Writer& out) const {
  const State& s = state_;
  for (int v : {s.ball_x, s.ball_y, s.ball_dir, s.pos, s.last_x, s.last_y}) out.I64(v);
  out.U8(s.strike ? 1 : 0);
  for (const auto& row : s.bricks) out.Array(std::span<const uint8_t>(row));
}

void Breakout::LoadGame(core::Reader& in) {
  State& s = state_;
  for (int* v : {&s.ball_x, &s.ball_y, &s.ball_dir, &s.pos, &s.last_x, &s.last_y}) {
    *v = static_cast<int>(in.I64());
  }
  s.strike = in.U8() != 0;
  for (auto& row : s.bricks) in.ArrayInto(std::span<uint8_t>(row));
}

}  // namespace qwr::envs
