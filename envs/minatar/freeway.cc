#include "envs/minatar/freeway.h"

#include <algorithm>
#include <cstdlib>

#include "core/serialize.h"

namespace qwr::envs {
namespace {

constexpr int kPlayerSpeed = 3;
constexpr int kTimeLimit = 2500;

}  // namespace

EnvSpec Freeway::Spec(const MinAtarOptions& options) { return MinAtarSpec("Freeway", 7, options); }

Freeway::Freeway(MinAtarOptions options) : MinAtarEnv(Spec(options), options) {}

void Freeway::RandomizeCars(bool initialize) {
  // eight speeds in 1..5, then eight directions (the original's draw order)
  std::array<int, 8> speeds{};
  for (int& v : speeds) v = 1 + static_cast<int>(rng().UniformInt(5));
  for (int& v : speeds) v *= rng().Uniform() < 0.5 ? -1 : 1;
  for (int i = 0; i < 8; ++i) {
    Car& car = state_.cars[i];
    if (initialize) {
      car.x = 0;
      car.y = i + 1;
    }
    car.timer = std::abs(speeds[i]);
    car.speed = speeds[i];
  }
}

void Freeway::GameReset() {
  state_ = State{};
  RandomizeCars(/*initialize=*/true);
  state_.pos = 9;
  state_.move_timer = kPlayerSpeed;
  state_.terminate_timer = kTimeLimit;
}

std::pair<double, bool> Freeway::GameStep(int action) {
  State& s = state_;
  double reward = 0.0;
  if (action == kUp && s.move_timer == 0) {
    s.move_timer = kPlayerSpeed;
    s.pos = std::max(0, s.pos - 1);
  } else if (action == kDown && s.move_timer == 0) {
    s.move_timer = kPlayerSpeed;
    s.pos = std::min(9, s.pos + 1);
  }

  // reaching the top scores and redraws the car speeds
  if (s.pos == 0) {
    reward += 1.0;
    RandomizeCars(/*initialize=*/false);
    s.pos = 9;
  }

  // cars: collision before and after each move; a hit sends the chicken back to the bottom
  for (Car& car : s.cars) {
    if (car.x == 4 && car.y == s.pos) s.pos = 9;
    if (car.timer == 0) {
      car.timer = std::abs(car.speed);
      car.x += car.speed > 0 ? 1 : -1;
      if (car.x < 0) car.x = 9;
      if (car.x > 9) car.x = 0;
      if (car.x == 4 && car.y == s.pos) s.pos = 9;
    } else {
      car.timer -= 1;
    }
  }

  if (s.move_timer > 0) s.move_timer -= 1;
  // the game's own end (terminate_timer < 0, step 2501) is a terminal, as in the original
  // (freeway.py:84-87); the training cap (2000 by default) truncates before it
  s.terminate_timer -= 1;
  return {reward, s.terminate_timer < 0};
}

void Freeway::Render() {
  const State& s = state_;
  Mark(/*channel=*/0, s.pos, /*column=*/4);
  for (const Car& car : s.cars) {
    Mark(/*channel=*/1, car.y, car.x);
    int back_x = car.speed > 0 ? car.x - 1 : car.x + 1;
    if (back_x < 0) back_x = 9;
    if (back_x > 9) back_x = 0;
    Mark(/*channel=*/1 + std::abs(car.speed), car.y, back_x);
  }
}

void Freeway::SaveGame(core::Writer& out) const {
  const State& s = state_;
  for (const Car& car : s.cars) {
    for (int v : {car.x, car.y, car.timer, car.speed}) out.I64(v);
  }
  for (int v : {s.pos, s.move_timer, s.terminate_timer}) out.I64(v);
}

void Freeway::LoadGame(core::Reader& in) {
  State& s = state_;
  for (Car& car : s.cars) {
    for (int* v : {&car.x, &car.y, &car.timer, &car.speed}) *v = static_cast<int>(in.I64());
  }
  for (int* v : {&s.pos, &s.move_timer, &s.terminate_timer}) *v = static_cast<int>(in.I64());
}

}  // namespace qwr::envs
