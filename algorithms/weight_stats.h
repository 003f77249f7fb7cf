// The advantage weights of the weighted-regression actors (QWR and AWR),
// w = min(exp(advantage / β), w_max), and the statistics both report about them.
#ifndef QWR_ALGORITHMS_WEIGHT_STATS_H_
#define QWR_ALGORITHMS_WEIGHT_STATS_H_

#include "algorithms/agent.h"

namespace qwr::algorithms {

// min(exp(advantage / beta), w_max)
double ClippedWeight(double advantage, double beta, double w_max);

// What the actor's weights looked like: over one batch, over one iteration, or (in QWR's Train)
// the sums of the per-step values.
struct WeightStats {
  double advantage_std = 0, weight_mean = 0, weight_max = 0, clipped_fraction = 0;

  // adds a batch's statistics to these sums (the maximum of the maxima)
  void Accumulate(const WeightStats& batch);
  // the sums divided by the number of batches (the maximum as it is)
  WeightStats MeanOver(double batches) const;
  // appends advantage_std, weight_mean, weight_max and weight_clipped_fraction, in that order
  void AppendTo(IterationStats& stats) const;
};

// The running sum, maximum and clip count of clipped weights.
class WeightTally {
 public:
  // ClippedWeight(advantage, beta, w_max), tallied; a weight above w_max counts as clipped
  double Add(double advantage, double beta, double w_max);
  // the tally over `count` weights, with the advantages' std as given
  WeightStats Over(double count, double advantage_std) const;

 private:
  double sum_ = 0, max_ = 0, clipped_ = 0;
};

}  // namespace qwr::algorithms

#endif  // QWR_ALGORITHMS_WEIGHT_STATS_H_
