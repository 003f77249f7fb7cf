// Helpers for the nn tests: random matrices and central-difference gradient checks in double.
#ifndef QWR_TESTS_ALGORITHMS_NN_GRAD_CHECK_H_
#define QWR_TESTS_ALGORITHMS_NN_GRAD_CHECK_H_

#include <algorithm>
#include <cmath>
#include <functional>
#include <vector>

#include "algorithms/nn/tensor.h"
#include "core/rng.h"

namespace qwr::nn::testing {

// A rows × cols matrix of U(lo, hi) draws.
inline Eigen::MatrixXd RandomMatrix(int rows, int cols, core::Rng& rng, double lo = -1.0,
                                    double hi = 1.0) {
  Eigen::MatrixXd m(rows, cols);
  for (int j = 0; j < cols; ++j) {
    for (int i = 0; i < rows; ++i) m(i, j) = rng.Uniform(lo, hi);
  }
  return m;
}

// ‖a − n‖ / max(‖a‖, ‖n‖) between an analytic and a numeric gradient (0 if both vanish).
inline double RelativeError(const Eigen::VectorXd& analytic, const Eigen::VectorXd& numeric) {
  const double scale = std::max(analytic.norm(), numeric.norm());
  return scale == 0.0 ? 0.0 : (analytic - numeric).norm() / scale;
}

// Central differences of `loss` with respect to the `size` values at `values`.
inline Eigen::VectorXd NumericGradient(double* values, Eigen::Index size,
                                       const std::function<double()>& loss, double h = 1e-6) {
  Eigen::VectorXd g(size);
  for (Eigen::Index i = 0; i < size; ++i) {
    const double saved = values[i];
    values[i] = saved + h;
    const double plus = loss();
    values[i] = saved - h;
    const double minus = loss();
    values[i] = saved;
    g(i) = (plus - minus) / (2.0 * h);
  }
  return g;
}

// The worst per-block relative error of the analytic gradients held in `params` (copied before
// any perturbation) against central differences of `loss`.
inline double WorstBlockError(const ParamList<double>& params,
                              const std::function<double()>& loss) {
  std::vector<Eigen::VectorXd> analytic;
  for (const auto& p : params) analytic.push_back(p.Grad());
  double worst = 0.0;
  for (size_t b = 0; b < params.size(); ++b) {
    const Eigen::VectorXd numeric = NumericGradient(params[b].value, params[b].size, loss);
    worst = std::max(worst, RelativeError(analytic[b], numeric));
  }
  return worst;
}

}  // namespace qwr::nn::testing

#endif  // QWR_TESTS_ALGORITHMS_NN_GRAD_CHECK_H_
