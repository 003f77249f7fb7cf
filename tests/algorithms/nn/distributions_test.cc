// Distributions: log-prob gradients, sample moments, entropy and mode against closed forms.
#include "algorithms/nn/distributions.h"

#include <catch2/catch.hpp>
#include <cmath>

#include "tests/algorithms/nn/grad_check.h"

namespace qwr::nn {
namespace {

using testing::NumericGradient;
using testing::RandomMatrix;
using testing::RelativeError;

constexpr double kPi = 3.14159265358979323846;

TEST_CASE("Gaussian log-prob equals the density formula and its gradients match differences") {
  core::Rng rng(21);
  Eigen::MatrixXd mean = RandomMatrix(3, 4, rng);
  Eigen::VectorXd log_std = RandomMatrix(3, 1, rng, -1.0, 0.5);
  const Eigen::MatrixXd a = RandomMatrix(3, 4, rng, -2.0, 2.0);
  const Eigen::MatrixXd w = RandomMatrix(1, 4, rng);
  Eigen::MatrixXd lp(1, 4);
  DiagGaussian<double>::LogProb(mean, log_std, a, lp);
  for (int b = 0; b < 4; ++b) {
    double expected = 0.0;
    for (int i = 0; i < 3; ++i) {
      const double s = std::exp(log_std(i));
      const double z = (a(i, b) - mean(i, b)) / s;
      expected += std::log(std::exp(-0.5 * z * z) / (s * std::sqrt(2 * kPi)));
    }
    CHECK(lp(0, b) == Approx(expected).epsilon(1e-12));
  }
  auto loss = [&] {
    Eigen::MatrixXd out(1, 4);
    DiagGaussian<double>::LogProb(mean, log_std, a, out);
    return (out.array() * w.array()).sum();
  };
  Eigen::MatrixXd dmean(3, 4);
  Eigen::VectorXd dlog_std(3);
  DiagGaussian<double>::LogProbGrad(mean, log_std, a, w, dmean, dlog_std);
  CHECK(RelativeError(dmean.reshaped(), NumericGradient(mean.data(), mean.size(), loss)) < 1e-6);
  CHECK(RelativeError(dlog_std, NumericGradient(log_std.data(), 3, loss)) < 1e-6);
}

TEST_CASE("Gaussian samples have the stated moments and the entropy is the closed form") {
  core::Rng rng(22);
  const int n = 20000;
  Eigen::MatrixXd mean(2, n);
  mean.row(0).setConstant(1.5);
  mean.row(1).setConstant(-0.5);
  Eigen::VectorXd log_std(2);
  log_std << std::log(0.4), std::log(2.0);
  Eigen::MatrixXd s(2, n);
  DiagGaussian<double>::Sample(mean, log_std, rng, s);
  // sample mean within 5 standard errors, sample std within 5 standard errors (≈ σ/√(2n))
  for (int i = 0; i < 2; ++i) {
    const double sigma = std::exp(log_std(i));
    const double m = s.row(i).mean();
    const double sd = std::sqrt((s.row(i).array() - m).square().mean());
    CHECK(std::abs(m - mean(i, 0)) < 5 * sigma / std::sqrt(n));
    CHECK(std::abs(sd - sigma) < 5 * sigma / std::sqrt(2.0 * n));
  }
  // closed form: Σ log σ + d/2 (1 + log 2π), and a Monte-Carlo estimate −E[log p]
  const double closed = std::log(0.4) + std::log(2.0) + (1.0 + std::log(2 * kPi));
  CHECK(DiagGaussian<double>::Entropy(log_std) == Approx(closed).epsilon(1e-14));
  Eigen::MatrixXd lp(1, n);
  DiagGaussian<double>::LogProb(mean, log_std, s, lp);
  CHECK(-lp.mean() == Approx(closed).margin(0.03));
  Eigen::MatrixXd mode(2, n);
  DiagGaussian<double>::Mode(mean, mode);
  CHECK(mode == mean);
}

TEST_CASE("Categorical log-prob gradients match central differences") {
  core::Rng rng(23);
  Eigen::MatrixXd logits = RandomMatrix(5, 4, rng, -2.0, 2.0);
  Eigen::MatrixXd a(1, 4);
  a << 0, 3, 4, 3;
  const Eigen::MatrixXd w = RandomMatrix(1, 4, rng);
  auto loss = [&] {
    Eigen::MatrixXd out(1, 4);
    Categorical<double>::LogProb(logits, a, out);
    return (out.array() * w.array()).sum();
  };
  Eigen::MatrixXd dlogits(5, 4);
  Categorical<double>::LogProbGrad(logits, a, w, dlogits);
  CHECK(RelativeError(dlogits.reshaped(), NumericGradient(logits.data(), logits.size(), loss)) <
        1e-6);
}

TEST_CASE("Categorical samples follow the softmax and the entropy is −Σ p log p") {
  core::Rng rng(24);
  const int n = 30000;
  Eigen::VectorXd l(4);
  l << 0.5, -1.0, 2.0, 0.0;
  Eigen::MatrixXd logits = l.replicate(1, n);
  // softmax by hand
  Eigen::VectorXd p = l.array().exp();
  p /= p.sum();
  Eigen::MatrixXd s(1, n);
  Categorical<double>::Sample(logits, rng, s);
  for (int k = 0; k < 4; ++k) {
    const double freq = (s.array() == k).cast<double>().mean();
    CHECK(std::abs(freq - p(k)) < 5 * std::sqrt(p(k) * (1 - p(k)) / n));
  }
  double closed = 0.0;
  for (int k = 0; k < 4; ++k) closed -= p(k) * std::log(p(k));
  Eigen::MatrixXd ent(1, 2);
  Categorical<double>::Entropy(logits.leftCols(2), ent);
  CHECK(ent(0, 0) == Approx(closed).epsilon(1e-13));
  Eigen::MatrixXd probs(4, 1);
  Categorical<double>::Probs(logits.leftCols(1), probs);
  CHECK((probs.col(0) - p).cwiseAbs().maxCoeff() < 1e-15);
  Eigen::MatrixXd mode(1, 1);
  Categorical<double>::Mode(logits.leftCols(1), mode);
  CHECK(mode(0, 0) == 2.0);
}

TEST_CASE("Sampling is reproducible from the seed") {
  Eigen::MatrixXf logits = Eigen::MatrixXf::Zero(3, 50), mean = Eigen::MatrixXf::Zero(2, 50);
  Eigen::VectorXf log_std = Eigen::VectorXf::Zero(2);
  Eigen::MatrixXf a1(1, 50), a2(1, 50), g1(2, 50), g2(2, 50);
  core::Rng r1(7), r2(7);
  Categorical<float>::Sample(logits, r1, a1);
  DiagGaussian<float>::Sample(mean, log_std, r1, g1);
  Categorical<float>::Sample(logits, r2, a2);
  DiagGaussian<float>::Sample(mean, log_std, r2, g2);
  CHECK(a1 == a2);
  CHECK(g1 == g2);
}

}  // namespace
}  // namespace qwr::nn
