// The QWR actor update's per-action coefficients from a supplied Q table instead of the critic,
// so the theorem tests exercise the production update rule (qwr::ActorCoefficients, then
// Actor::SampleFromStored + Actor::Step) with the true Q.
#ifndef QWR_TESTS_ALGORITHMS_THEORY_QWR_COEFFICIENTS_H_
#define QWR_TESTS_ALGORITHMS_THEORY_QWR_COEFFICIENTS_H_

#include "algorithms/qwr/qwr_agent.h"

namespace qwr::algorithms::theory {

// `q` (reward units) and `mu` are 1 × B·n, sample j of state i in column i·n + j.
inline Matf QwrCoefficients(const Matf& q, const Matf& mu, int n, const qwr::QwrSettings& s) {
  Matf coeffs(1, q.cols());
  qwr::ActorCoefficients(q, mu, n, s, coeffs);
  return coeffs;
}

}  // namespace qwr::algorithms::theory

#endif  // QWR_TESTS_ALGORITHMS_THEORY_QWR_COEFFICIENTS_H_
