// The running observation normalizer: freezing after N samples, two-pass agreement, save/load.
#include "algorithms/nn/normalizer.h"

#include <catch2/catch.hpp>
#include <cmath>

#include "tests/algorithms/nn/grad_check.h"

namespace qwr::nn {
namespace {

TEST_CASE("The normalizer matches a two-pass mean and std and freezes after N samples") {
  core::Rng rng(31);
  const int n = 100;
  const Eigen::MatrixXd first = testing::RandomMatrix(3, n, rng, -5.0, 10.0);
  const Eigen::MatrixXd later = testing::RandomMatrix(3, 40, rng, 50.0, 60.0);
  RunningNormalizer norm(/*dim=*/3, /*max_samples=*/n);
  norm.Update(first.leftCols(60));
  CHECK_FALSE(norm.frozen());
  // a batch crossing the limit counts only up to it
  Eigen::MatrixXd crossing(3, 50);
  crossing << first.rightCols(40), later.leftCols(10);
  norm.Update(crossing);
  CHECK(norm.frozen());
  CHECK(norm.count() == n);
  for (int b = 10; b < 40; ++b) {
    norm.Update(std::span<const double>(later.col(b).data(), 3));
  }
  CHECK(norm.count() == n);
  for (int i = 0; i < 3; ++i) {
    const double mean = first.row(i).mean();
    const double sd = std::sqrt((first.row(i).array() - mean).square().sum() / n);
    CHECK(norm.mean(i) == Approx(mean).epsilon(1e-12));
    CHECK(norm.std(i) == Approx(sd).epsilon(1e-12));
  }
  Eigen::MatrixXf out(3, 1);
  norm.Normalize<float>(first.col(0), out);
  const double expected = (first(1, 0) - norm.mean(1)) / (norm.std(1) + 1e-5);
  CHECK(out(1, 0) == Approx(expected).epsilon(1e-6));
}

TEST_CASE("The normalizer state round-trips exactly") {
  core::Rng rng(32);
  const Eigen::MatrixXd data = testing::RandomMatrix(4, 30, rng);
  RunningNormalizer a(4, /*max_samples=*/300000), b(4);
  a.Update(data);
  core::Writer out;
  a.Save(out);
  core::Reader in(out.bytes(), "test");
  b.Load(in);
  CHECK(in.AtEnd());
  a.Update(data.leftCols(5));
  b.Update(data.leftCols(5));
  CHECK(b.count() == 35);
  for (int i = 0; i < 4; ++i) {
    CHECK(a.mean(i) == b.mean(i));
    CHECK(a.std(i) == b.std(i));
  }
}

}  // namespace
}  // namespace qwr::nn
