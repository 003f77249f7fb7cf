// Small helpers for the scripted MinAtar scenarios.
#ifndef QWR_TESTS_ENVS_MINATAR_MINATAR_TEST_UTIL_H_
#define QWR_TESTS_ENVS_MINATAR_MINATAR_TEST_UTIL_H_

#include <array>

#include "envs/env.h"
#include "envs/minatar/minatar_env.h"

namespace qwr::envs::testing {

// Options for scripted scenarios: no sticky actions.
inline MinAtarOptions NotSticky() { return MinAtarOptions{/*sticky_prob=*/0.0, /*ramping=*/true}; }

// One step with discrete action `a`.
inline StepResult Act(Env& env, int a) {
  const std::array<double, 1> action = {static_cast<double>(a)};
  return env.Step(action);
}

// Observation cell [channel][row][column] of a MinAtar env.
inline double Cell(const Env& env, int channel, int row, int column) {
  return env.obs()[(channel * 10 + row) * 10 + column];
}

// Number of set cells in one channel.
inline int ChannelCount(const Env& env, int channel) {
  int n = 0;
  for (int i = 0; i < 100; ++i) n += env.obs()[channel * 100 + i] != 0.0;
  return n;
}

}  // namespace qwr::envs::testing

#endif  // QWR_TESTS_ENVS_MINATAR_MINATAR_TEST_UTIL_H_
