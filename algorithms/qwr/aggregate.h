// F, the aggregate over the sampled next-state Q values of QWR's critic target:
//   avg: Σ_j p_j x_j (p_j = 1/n when sampled, μ(a_j) when discrete actions are enumerated)
//   max: max_j x_j
//   lse: τ · log((1/n) Σ_j exp(x_j / τ)), unweighted (trax takes MAX and LSE over all
//        enumerated actions without μ weights); computed with the maximum factored out.
#ifndef QWR_ALGORITHMS_QWR_AGGREGATE_H_
#define QWR_ALGORITHMS_QWR_AGGREGATE_H_

#include <algorithm>
#include <cmath>

#include "algorithms/qwr/settings.h"

namespace qwr::algorithms::qwr {

template <typename T>
T AggregateValues(const T* x, const T* p, int n, Aggregate f, double temperature) {
  if (f == Aggregate::kAvg) {
    T sum = 0;
    for (int j = 0; j < n; ++j) sum += p[j] * x[j];
    return sum;
  }
  const T top = *std::max_element(x, x + n);
  if (f == Aggregate::kMax) return top;
  const T tau = static_cast<T>(temperature);
  T sum = 0;
  for (int j = 0; j < n; ++j) sum += std::exp((x[j] - top) / tau);
  return top + tau * (std::log(sum) - std::log(static_cast<T>(n)));
}

}  // namespace qwr::algorithms::qwr

#endif  // QWR_ALGORITHMS_QWR_AGGREGATE_H_
