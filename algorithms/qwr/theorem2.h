// Theorem 2 of the QWR paper (appendix A.3), computed for the report (`qwr report` passes the
// result into reports::ReportData): on the enumerated discrete chain of envs/toy/chain.h
// (indices 0..states-1 one-hot, the goal at `states`, a left step at 0 stays put; no time limit,
// discount gamma; the application passes envs::Chain::kGoalIndex as `states`) with one fixed
// behaviour policy μ and its exact Q_μ (policy evaluation by dynamic programming standing in for a
// converged critic), the production QWR actor update (qwr::ActorCoefficients with
// normalize_advantages = false and no weight clip, then Actor::Step) moves a tabular policy to π* =
// μ exp((Q_μ − V_μ) / β) / Z. The KL(π* ‖ π) per actor step is what the report plots.
#ifndef QWR_ALGORITHMS_QWR_THEOREM2_H_
#define QWR_ALGORITHMS_QWR_THEOREM2_H_

#include <vector>

namespace qwr::algorithms::qwr {

struct Theorem2Options {
  int states = 20;              // chain indices 0..states-1; the goal is index `states`
  double gamma = 0.9;           // discount of Q_μ
  double beta = 0.1;            // temperature of π*
  double mu_right = 0.5;        // μ(right | s) in every state
  int actor_steps = 2000;       // full-batch actor steps (every state once per step)
  double actor_lr = 1e-2;       // Adam step size
  unsigned long long seed = 9;  // policy initialization
};

struct Theorem2Result {
  std::vector<double> kl;  // kl[t]: mean over states of KL(π* ‖ π) after t actor steps
  std::vector<double> pi_star_right;  // π*(right | k), k = 0..states-1
  std::vector<double> pi_right;       // the learned π(right | k) after the last step
};

Theorem2Result RunTheorem2(const Theorem2Options& options = {});

}  // namespace qwr::algorithms::qwr

#endif  // QWR_ALGORITHMS_QWR_THEOREM2_H_
