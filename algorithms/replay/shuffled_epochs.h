// Minibatches that walk shuffled epochs of a fixed index set without replacement, as xbpeng/awr
// forms them (learning/awr_agent.py:255-316): the set is reshuffled every ceil(N / B) steps and
// minibatch `step` takes indices (step · B + i) mod N of the current order.
#ifndef QWR_ALGORITHMS_REPLAY_SHUFFLED_EPOCHS_H_
#define QWR_ALGORITHMS_REPLAY_SHUFFLED_EPOCHS_H_

#include <cstdint>
#include <span>
#include <stdexcept>
#include <utility>
#include <vector>

#include "core/rng.h"

namespace qwr::algorithms::replay {

class ShuffledEpochs {
 public:
  // the index set of a new phase (its order is kept until the first Fill shuffles it)
  std::vector<int64_t>& mutable_rows() { return rows_; }

  // minibatch `step` (0, 1, ... within the phase) of out.size() indices
  void Fill(int step, core::Rng& rng, std::span<int64_t> out) {
    const int64_t n = static_cast<int64_t>(rows_.size());
    if (n == 0) throw std::logic_error("ShuffledEpochs: no rows to draw from");
    const int64_t b = static_cast<int64_t>(out.size());
    const int64_t steps_per_shuffle = (n + b - 1) / b;
    if (step % steps_per_shuffle == 0) {
      // Fisher-Yates
      for (int64_t i = n - 1; i > 0; --i) {
        std::swap(rows_[i], rows_[rng.UniformInt(static_cast<uint64_t>(i + 1))]);
      }
    }
    for (int64_t i = 0; i < b; ++i) out[i] = rows_[(step * b + i) % n];
  }

 private:
  std::vector<int64_t> rows_;
};

}  // namespace qwr::algorithms::replay

#endif  // QWR_ALGORITHMS_REPLAY_SHUFFLED_EPOCHS_H_
