// AWR's memorizing policy (`policy_arch = table`): a softmax over a table of logits with one row
// per distinct observation of the replay buffer (the linear head on one-hot features of the
// observation, no parameter shared between observations), refitted every iteration by the exact
// maximizer of AWR's actor objective  J(π) = Σ_rows w_i log π(a_i | s_i):
//   π(a | s) = W(s, a) / W(s),   W(s, a) = Σ_{rows i with s_i = s, a_i = a} w_i
// (per observation, J is a weighted cross-entropy whose maximizer is the weighted frequency),
// with a prior: a pseudo-weight kPriorWeight per observation spread evenly over the actions, so
// that an action not yet taken in a state keeps a chance of being explored (the maximizer of J
// plus kPriorWeight/|A| Σ_a log π(a | s) per observation). The minibatch SGD of the network
// policies ascends the same objective in expectation over uniform row samples.
// An observation is the same state exactly when its float vector is bit-identical to a stored
// one; an unseen observation takes the row of the nearest stored one (Euclidean distance on the
// normalized observations), so the table is the narrow-kernel limit of the Fourier memorizer.
// Theorem 1 in one line: where every buffer state has one action, W(s, a) > 0 for that action
// only, so the mode of π is the buffer action whatever the weights (π clones the buffer); where
// states repeat with both actions, π is the advantage-weighted action frequency and improves.
#ifndef QWR_ALGORITHMS_AWR_TABLE_POLICY_H_
#define QWR_ALGORITHMS_AWR_TABLE_POLICY_H_

#include <cstdint>
#include <span>
#include <string>
#include <unordered_map>
#include <vector>

#include "algorithms/actor.h"
#include "algorithms/agent.h"
#include "algorithms/replay/replay_buffer.h"
#include "core/rng.h"
#include "core/serialize.h"

namespace qwr::algorithms::awr {

class TablePolicy {
 public:
  // the prior's pseudo-weight per observation, spread evenly over the actions
  static constexpr double kPriorWeight = 1.0;

  TablePolicy(int obs_size, int actions);

  // Refits the table from every step row of `buffer` with weight `weights[row]` (entries of
  // rows without an action are ignored); `normalizer` gives the coordinates of the nearest-
  // neighbour search.
  void Fit(const replay::ReplayBuffer& buffer, std::span<const double> weights,
           const ObsNormalizer& normalizer);

  // the logits of raw observation `obs` (normalized: `obs_norm`, one column): its own row, the
  // nearest row if unseen, zeros (uniform) while the table is empty
  void Logits(std::span<const float> obs, const Eigen::Ref<const Matf>& obs_norm,
              std::span<float> logits) const;
  void Act(std::span<const double> obs, const Eigen::Ref<const Matf>& obs_norm, ActMode mode,
           core::Rng& rng, std::span<double> action, std::span<float> dist) const;

  // agreement of the mode with the buffer action, mean log-probability of the buffer actions and
  // mean entropy, on buffer rows (all of which are in the table after a Fit)
  Actor::BufferFit FitOnBuffer(const replay::ReplayBuffer& buffer,
                               std::span<const int64_t> rows) const;

  int64_t size() const { return static_cast<int64_t>(keys_.size()); }
  int actions() const { return actions_; }
  void Save(core::Writer& out) const;
  void Load(core::Reader& in);
  uint64_t ParameterHash() const;
  bool ParametersFinite() const;

 private:
  std::string Key(std::span<const float> obs) const;
  int64_t Nearest(const Eigen::Ref<const Matf>& obs_norm) const;

  int obs_size_, actions_;
  std::vector<std::string> keys_;                   // per row: the observation's float bytes
  std::vector<float> norm_;                         // per row: the normalized observation
  std::vector<float> logits_;                       // per row: `actions_` logits
  std::unordered_map<std::string, int64_t> index_;  // key → row
};

// The state-determines-action diagnostics of a table policy, with the keys and the row subset of
// AppendFitStats (policy_entropy, buffer_action_logprob, buffer_action_agreement).
void AppendTableFitStats(IterationStats& stats, const replay::ReplayBuffer& buffer,
                         const TablePolicy& table);

}  // namespace qwr::algorithms::awr

#endif  // QWR_ALGORITHMS_AWR_TABLE_POLICY_H_
