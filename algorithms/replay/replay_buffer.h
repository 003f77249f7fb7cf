// The replay buffer: every collected step with the parameters μ of the distribution that chose
// its action, in collection order, so that multi-step slices and TD(λ) targets can be formed.
//
// Rows are states. A row where an action was taken ("step row") holds obs, μ, action, reward and
// the episode-end flags of that step; its next state is the following row. A truncated episode
// (time limit) is followed by a "final row": the last observation with the policy's μ there and no
// action, needed to bootstrap V(s_last). A terminated episode needs none (its value is 0). The
// episode still open at the end of an iteration continues in the next iteration's rows, so slices
// may cross iteration boundaries; its current observation is kept as the open tail (for AWR's
// bootstrap) until the next step row arrives.
#ifndef QWR_ALGORITHMS_REPLAY_REPLAY_BUFFER_H_
#define QWR_ALGORITHMS_REPLAY_REPLAY_BUFFER_H_

#include <cstdint>
#include <span>
#include <vector>

#include "core/rng.h"
#include "core/serialize.h"

namespace qwr::algorithms::replay {

// How much the buffer keeps: the rows of the last `value` iterations (QWR's n_replay_epochs)
// or the last `value` step rows (AWR's FIFO of 50,000).
struct Capacity {
  enum class Kind { kIterations, kSteps };
  Kind kind = Kind::kIterations;
  int64_t value = 50;
};

class ReplayBuffer {
 public:
  ReplayBuffer(int obs_size, int action_size, int dist_size, Capacity capacity);

  // a state where `action` was taken, with the step's reward and end flags
  void AddStep(std::span<const double> obs, std::span<const float> dist,
               std::span<const double> action, double reward, bool terminated, bool truncated);
  // the last observation of a truncated episode (no action taken there)
  void AddFinal(std::span<const double> obs, std::span<const float> dist);
  // the current observation of the episode still open after collection
  void SetOpenTail(std::span<const double> obs);
  // evicts the oldest rows the capacity no longer holds, counting the current iteration's:
  // called after collection and before training, so that training sees at most the capacity
  void EvictToCapacity();
  // closes the current iteration (rows added later belong to the next one)
  void EndIteration();

  // rows currently held, oldest first (index 0 .. size()-1)
  int64_t size() const { return static_cast<int64_t>(reward_.size()); }
  int64_t num_steps() const { return num_steps_; }
  int iteration() const { return iteration_; }
  // first row collected in the latest iteration (rows before it are older data)
  int64_t first_row_of_iteration() const { return first_new_row_; }

  const float* obs(int64_t row) const { return &obs_[row * obs_size_]; }
  const float* dist(int64_t row) const { return &dist_[row * dist_size_]; }
  const float* action(int64_t row) const { return &action_[row * action_size_]; }
  float reward(int64_t row) const { return reward_[row]; }
  bool has_action(int64_t row) const { return flags_[row] & kHasAction; }
  bool terminated(int64_t row) const { return flags_[row] & kTerminated; }
  bool truncated(int64_t row) const { return flags_[row] & kTruncated; }
  // the row after a step row is its next state; for the newest step row of the open episode
  // the next state is the open tail, which has no row
  bool has_next_row(int64_t row) const { return row + 1 < size(); }
  bool has_open_tail() const { return has_tail_; }
  const float* open_tail() const { return tail_.data(); }

  int obs_size() const { return obs_size_; }
  int action_size() const { return action_size_; }
  int dist_size() const { return dist_size_; }

  // Steps used by a slice of up to `horizon` steps starting at step row `start`: stops after
  // a terminated or truncated step. 0 if `start` is not a step row or the slice would need a
  // row that does not exist yet (the newest steps of the open episode).
  int SliceLength(int64_t start, int horizon) const;
  // A uniformly drawn slice start with SliceLength(start, horizon) > 0 (rejection sampling).
  int64_t SampleStart(core::Rng& rng, int horizon) const;

  void Save(core::Writer& out) const;
  void Load(core::Reader& in);

 private:
  enum Flag : uint8_t { kHasAction = 1, kTerminated = 2, kTruncated = 4 };
  void AppendRow(std::span<const double> obs, std::span<const float> dist);
  void EvictFront(int64_t rows);

  int obs_size_, action_size_, dist_size_;
  Capacity capacity_;
  std::vector<float> obs_, dist_, action_, reward_;
  std::vector<uint8_t> flags_;
  std::vector<int32_t> row_iteration_;
  int64_t num_steps_ = 0;
  int iteration_ = 0;
  int64_t first_new_row_ = 0;
  bool has_tail_ = false;
  std::vector<float> tail_;
};

}  // namespace qwr::algorithms::replay

#endif  // QWR_ALGORITHMS_REPLAY_REPLAY_BUFFER_H_
