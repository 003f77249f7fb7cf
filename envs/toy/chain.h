// Deterministic chains for AWR's state-determines-action case (docs: spec section 11 of
// minatar.md, design 1).
//   observation: ChainContinuous {2}: the position x in [0, 1] and the time t / 50 (with the time
//     in the state, the random walk's revisits of a position are distinct states too, so every
//     state of its buffer has exactly one action: Theorem 1's premise); ChainGrid {1}: x only,
//     so that its states repeat within and across episodes (the control)
//   actions Discrete(2): 0 = left, 1 = right; x' = x -/+ 0.05, where a left step below 0 stays
//     put (the spec's clip to 0 would merge the start offsets of different episodes)
//   reward: 1 on reaching x >= 1, which is terminal; 0 otherwise
//   truncates: 50 steps
//   start: ChainContinuous draws x0 ~ U(0, 0.3) from the reset seed, so states never repeat
//     across episodes; ChainGrid draws its start index k0 uniformly from {0, ..., 19} (x0 =
//     0.05 k0, on the grid), so its states repeat and each is seen with both actions often (the
//     control; with the single start x0 = 0.15 the states near the goal were visited too rarely
//     for an AWR whose policy fits each state separately to improve there: docs/results.md)
// Exact arithmetic: the state is an integer index k plus a fractional offset f in [0, 0.05)
// fixed at the start, x = 0.05 k + f; the goal is k = 20 (x >= 1 exactly when k >= 20, since
// f < 0.05), and a left step from k = 0 keeps k = 0. No float drift can keep x from reaching 1.
#ifndef QWR_ENVS_TOY_CHAIN_H_
#define QWR_ENVS_TOY_CHAIN_H_

#include <cstdint>
#include <span>
#include <string>
#include <utility>

#include "envs/env.h"

namespace qwr::envs {

// The chain shared by ChainContinuous and ChainGrid; only the start distribution differs.
class Chain : public Env {
 public:
  static constexpr double kStep = 0.05;  // the move per action
  static constexpr int kGoalIndex = 20;  // x = 1
  static constexpr int kHorizon = 50;    // steps until truncation
  static constexpr int kLeft = 0;
  static constexpr int kRight = 1;

  // Expected undiscounted (or gamma-discounted: the reward of step t weighs gamma^(t-1)) return
  // from start index k0, by dynamic programming over indices 0..20 and the steps left:
  // the optimal policy maximizes, the behaviour policy picks left/right with probability 1/2.
  static double OptimalReturnFrom(int start_index, double gamma = 1.0);
  static double UniformReturnFrom(int start_index, double gamma = 1.0);

  int index() const { return index_; }
  double offset() const { return offset_; }
  double x() const;

 protected:
  Chain(std::string name, bool observe_time);
  // the spec of a chain that observes (state, time) or the state alone
  static EnvSpec SpecOf(std::string name, bool observe_time);
  // Sets index_ and offset_ for a new episode.
  virtual void DrawStart(uint64_t seed) = 0;

  int index_ = 0;
  double offset_ = 0.0;

 private:
  void Observe(int t);
  bool observe_time_;
  void ResetImpl(uint64_t seed) final;
  std::pair<double, bool> StepImpl(std::span<const double> action) final;
  void SaveImpl(core::Writer& out) const final;
  void LoadImpl(core::Reader& in) final;
};

// x0 ~ U(0, 0.3): start index k0 = floor(x0 / 0.05) is uniform on {0, ..., 5}.
class ChainContinuous : public Chain {
 public:
  ChainContinuous();
  static EnvSpec Spec() { return SpecOf("ChainContinuous", /*observe_time=*/true); }
  // Expected returns over the start distribution (the mean over k0 = 0..5 of the *From values).
  static double OptimalReturn(double gamma = 1.0);
  static double UniformReturn(double gamma = 1.0);

 private:
  void DrawStart(uint64_t seed) override;
};

// k0 uniform on {0, ..., 19}, offset 0: the control where states repeat.
class ChainGrid : public Chain {
 public:
  ChainGrid();
  static EnvSpec Spec() { return SpecOf("ChainGrid", /*observe_time=*/false); }
  // expected returns over the start distribution (the mean over k0 = 0..19)
  static double OptimalReturn(double gamma = 1.0);
  static double UniformReturn(double gamma = 1.0);

 private:
  void DrawStart(uint64_t seed) override;
};

}  // namespace qwr::envs

#endif  // QWR_ENVS_TOY_CHAIN_H_
