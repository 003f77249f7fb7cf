#include "algorithms/weight_stats.h"

#include <algorithm>
#include <cmath>

namespace qwr::algorithms {

double ClippedWeight(double advantage, double beta, double w_max) {
  return std::min(std::exp(advantage / beta), w_max);
}

void WeightStats::Accumulate(const WeightStats& batch) {
  advantage_std += batch.advantage_std;
  weight_mean += batch.weight_mean;
  weight_max = std::max(weight_max, batch.weight_max);
  clipped_fraction += batch.clipped_fraction;
}

WeightStats WeightStats::MeanOver(double batches) const {
  return {advantage_std / batches, weight_mean / batches, weight_max, clipped_fraction / batches};
}

void WeightStats::AppendTo(IterationStats& stats) const {
  stats.emplace_back("advantage_std", advantage_std);
  stats.emplace_back("weight_mean", weight_mean);
  stats.emplace_back("weight_max", weight_max);
  stats.emplace_back("weight_clipped_fraction", clipped_fraction);
}

double WeightTally::Add(double advantage, double beta, double w_max) {
  const double raw = std::exp(advantage / beta);
  // a NaN weight stays NaN (in the sum) and the maximum skips it
  const double w = std::min(raw, w_max);
  sum_ += w;
  max_ = std::max(max_, w);
  clipped_ += raw > w_max;
  return w;
}

WeightStats WeightTally::Over(double count, double advantage_std) const {
  return {advantage_std, sum_ / count, max_, clipped_ / count};
}

}  // namespace qwr::algorithms
