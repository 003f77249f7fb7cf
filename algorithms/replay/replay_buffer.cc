#include "algorithms/replay/replay_buffer.h"

#include <algorithm>
#include <stdexcept>

namespace qwr::algorithms::replay {

ReplayBuffer::ReplayBuffer(int obs_size, int action_size, int dist_size, Capacity capacity)
    : obs_size_(obs_size),
      action_size_(action_size),
      dist_size_(dist_size),
      capacity_(capacity),
      tail_(obs_size, 0.0f) {}

void ReplayBuffer::AppendRow(std::span<const double> obs, std::span<const float> dist) {
  if (static_cast<int>(obs.size()) != obs_size_ || static_cast<int>(dist.size()) != dist_size_) {
    throw std::logic_error("ReplayBuffer: observation or distribution of the wrong size");
  }
  for (double v : obs) obs_.push_back(static_cast<float>(v));
  dist_.insert(dist_.end(), dist.begin(), dist.end());
  row_iteration_.push_back(iteration_);
  has_tail_ = false;
}

void ReplayBuffer::AddStep(std::span<const double> obs, std::span<const float> dist,
                           std::span<const double> action, double reward, bool terminated,
                           bool truncated) {
  if (static_cast<int>(action.size()) != action_size_) {
    throw std::logic_error("ReplayBuffer: action of the wrong size");
  }
  AppendRow(obs, dist);
  for (double v : action) action_.push_back(static_cast<float>(v));
  reward_.push_back(static_cast<float>(reward));
  flags_.push_back(kHasAction | (terminated ? kTerminated : 0) | (truncated ? kTruncated : 0));
  ++num_steps_;
}

void ReplayBuffer::AddFinal(std::span<const double> obs, std::span<const float> dist) {
  AppendRow(obs, dist);
  action_.insert(action_.end(), action_size_, 0.0f);
  reward_.push_back(0.0f);
  flags_.push_back(0);
}

void ReplayBuffer::SetOpenTail(std::span<const double> obs) {
  std::transform(obs.begin(), obs.end(), tail_.begin(), [](double v) { return float(v); });
  has_tail_ = true;
}

void ReplayBuffer::EvictToCapacity() {
  // evict whole rows from the front; a final row leaves together with its step row
  int64_t evict = 0;
  if (capacity_.kind == Capacity::Kind::kIterations) {
    // the current iteration counts as one of the `value` kept (trax actor_critic.py:188-195
    // trains on epochs -1 .. -n_replay_epochs, the newest included)
    const int oldest_kept = iteration_ + 1 - static_cast<int>(capacity_.value);
    while (evict < size() && row_iteration_[evict] < oldest_kept) ++evict;
  } else {
    // at most `value` step rows (xbpeng replay_buffer.py frees space before storing a path)
    int64_t steps = num_steps_;
    while (steps > capacity_.value && evict < size()) {
      steps -= has_action(evict) ? 1 : 0;
      ++evict;
    }
    while (evict < size() && !has_action(evict)) ++evict;
  }
  EvictFront(evict);
  first_new_row_ = std::max<int64_t>(0, first_new_row_ - evict);
}

void ReplayBuffer::EndIteration() {
  ++iteration_;
  first_new_row_ = size();
}

void ReplayBuffer::EvictFront(int64_t rows) {
  if (rows <= 0) return;
  for (int64_t r = 0; r < rows; ++r) num_steps_ -= has_action(r) ? 1 : 0;
  obs_.erase(obs_.begin(), obs_.begin() + rows * obs_size_);
  dist_.erase(dist_.begin(), dist_.begin() + rows * dist_size_);
  action_.erase(action_.begin(), action_.begin() + rows * action_size_);
  reward_.erase(reward_.begin(), reward_.begin() + rows);
  flags_.erase(flags_.begin(), flags_.begin() + rows);
  row_iteration_.erase(row_iteration_.begin(), row_iteration_.begin() + rows);
}

int ReplayBuffer::SliceLength(int64_t start, int horizon) const {
  if (start < 0 || start >= size() || !has_action(start)) return 0;
  for (int k = 0; k < horizon; ++k) {
    const int64_t row = start + k;
    // every step of the slice needs its next state as a row
    if (!has_next_row(row)) return 0;
    if (terminated(row) || truncated(row)) return k + 1;
  }
  return horizon;
}

int64_t ReplayBuffer::SampleStart(core::Rng& rng, int horizon) const {
  if (num_steps_ == 0) throw std::logic_error("ReplayBuffer: sampling from an empty buffer");
  for (int attempt = 0; attempt < 1000000; ++attempt) {
    const int64_t row = static_cast<int64_t>(rng.UniformInt(static_cast<uint64_t>(size())));
    if (SliceLength(row, horizon) > 0) return row;
  }
  throw std::logic_error("ReplayBuffer: no valid slice start");
}

void ReplayBuffer::Save(core::Writer& out) const {
  out.Tag("replay");
  out.I64(obs_size_);
  out.I64(action_size_);
  out.I64(dist_size_);
  out.Vec(obs_);
  out.Vec(dist_);
  out.Vec(action_);
  out.Vec(reward_);
  out.Vec(flags_);
  out.Vec(row_iteration_);
  out.I64(num_steps_);
  out.I64(iteration_);
  out.I64(first_new_row_);
  out.U8(has_tail_);
  out.Vec(tail_);
}

void ReplayBuffer::Load(core::Reader& in) {
  in.Tag("replay");
  if (in.I64() != obs_size_ || in.I64() != action_size_ || in.I64() != dist_size_) {
    in.Fail("replay buffer of different dimensions");
  }
  obs_ = in.Vec<float>();
  dist_ = in.Vec<float>();
  action_ = in.Vec<float>();
  reward_ = in.Vec<float>();
  flags_ = in.Vec<uint8_t>();
  row_iteration_ = in.Vec<int32_t>();
  num_steps_ = in.I64();
  iteration_ = static_cast<int>(in.I64());
  first_new_row_ = in.I64();
  has_tail_ = in.U8() != 0;
  tail_ = in.Vec<float>();
}

}  // namespace qwr::algorithms::replay
