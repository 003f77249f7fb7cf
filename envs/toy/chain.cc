#include "envs/toy/chain.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

#include "core/rng.h"
#include "core/serialize.h"

namespace qwr::envs {
namespace {

constexpr int kStartIndices = 6;  // x0 ~ U(0, 0.3) covers indices 0..5

// v[k] = expected return from index k with `steps` steps left, under the uniform policy
// (left and right with probability 1/2 each), or taking the better action when `optimal`.
double ChainDp(int start_index, bool optimal, double gamma) {
  std::array<double, Chain::kGoalIndex> v{};  // zero steps left: nothing more to earn
  for (int steps = 1; steps <= Chain::kHorizon; ++steps) {
    std::array<double, Chain::kGoalIndex> next{};
    for (int k = 0; k < Chain::kGoalIndex; ++k) {
      const double right = k + 1 == Chain::kGoalIndex ? 1.0 : gamma * v[k + 1];
      const double left = gamma * v[std::max(0, k - 1)];
      next[k] = optimal ? std::max(left, right) : 0.5 * (left + right);
    }
    v = next;
  }
  return v[start_index];
}

}  // namespace

double Chain::OptimalReturnFrom(int start_index, double gamma) {
  return ChainDp(start_index, /*optimal=*/true, gamma);
}

double Chain::UniformReturnFrom(int start_index, double gamma) {
  return ChainDp(start_index, /*optimal=*/false, gamma);
}

EnvSpec Chain::SpecOf(std::string name, bool observe_time) {
  return EnvSpec{
      std::move(name), "toy", {observe_time ? 2 : 1}, core::ActionSpace::Discrete(2), kHorizon};
}

Chain::Chain(std::string name, bool observe_time)
    : Env(SpecOf(std::move(name), observe_time)), observe_time_(observe_time) {}

void Chain::Observe(int t) {
  obs_[0] = x();
  if (observe_time_) obs_[1] = static_cast<double>(t) / kHorizon;
}

double Chain::x() const { return std::min(1.0, kStep * index_ + offset_); }

void Chain::ResetImpl(uint64_t seed) {
  DrawStart(seed);
  Observe(/*t=*/0);
}

std::pair<double, bool> Chain::StepImpl(std::span<const double> action) {
  const int a = static_cast<int>(action[0]);
  if (a != kLeft && a != kRight) {
    throw std::logic_error(spec().name + ": action " + std::to_string(a) + " outside {0, 1}");
  }
  // a left step that would leave [0, 1] is a no-op (the spec's clip would map every x < 0.05 to
  // 0 and make states of different episodes coincide); the index dynamics, and so every
  // return, are the same as with the clip
  if (a == kRight) {
    index_ += 1;
  } else if (index_ > 0) {
    index_ -= 1;
  }
  // the base counts this step after StepImpl returns
  Observe(elapsed_steps() + 1);
  const bool goal = index_ >= kGoalIndex;
  return {goal ? 1.0 : 0.0, goal};
}

void Chain::SaveImpl(core::Writer& out) const {
  out.I64(index_);
  out.F64(offset_);
}

void Chain::LoadImpl(core::Reader& in) {
  index_ = static_cast<int>(in.I64());
  offset_ = in.F64();
}

ChainContinuous::ChainContinuous() : Chain("ChainContinuous", /*observe_time=*/true) {}

void ChainContinuous::DrawStart(uint64_t seed) {
  // x0 = 0.3 u = 0.05 (6 u): the integer part of 6 u is the index, the rest the offset
  core::Rng rng(seed);
  const double scaled = kStartIndices * rng.Uniform();
  index_ = std::min(kStartIndices - 1, static_cast<int>(std::floor(scaled)));
  offset_ = std::clamp(kStep * (scaled - index_), 0.0, std::nextafter(kStep, 0.0));
}

double ChainContinuous::OptimalReturn(double gamma) {
  double sum = 0.0;
  for (int k = 0; k < kStartIndices; ++k) sum += OptimalReturnFrom(k, gamma);
  return sum / kStartIndices;
}

double ChainContinuous::UniformReturn(double gamma) {
  double sum = 0.0;
  for (int k = 0; k < kStartIndices; ++k) sum += UniformReturnFrom(k, gamma);
  return sum / kStartIndices;
}

ChainGrid::ChainGrid() : Chain("ChainGrid", /*observe_time=*/false) {}

void ChainGrid::DrawStart(uint64_t seed) {
  // k0 uniform on {0, ..., 19}: every grid state is a start, offset 0
  core::Rng rng(seed);
  index_ = std::min(kGoalIndex - 1, static_cast<int>(std::floor(kGoalIndex * rng.Uniform())));
  offset_ = 0.0;
}

double ChainGrid::OptimalReturn(double gamma) {
  double sum = 0.0;
  for (int k = 0; k < kGoalIndex; ++k) sum += OptimalReturnFrom(k, gamma);
  return sum / kGoalIndex;
}

double ChainGrid::UniformReturn(double gamma) {
  double sum = 0.0;
  for (int k = 0; k < kGoalIndex; ++k) sum += UniformReturnFrom(k, gamma);
  return sum / kGoalIndex;
}

}  // namespace qwr::envs
