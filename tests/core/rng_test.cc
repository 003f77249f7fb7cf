#include "core/rng.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "core/serialize.h"

namespace qwr::core {
namespace {

TEST_CASE("Rng golden values pin the engine, the seeding and the stream derivation") {
  // computed by an independent Python implementation of splitmix64 + xoshiro256** + FNV-1a
  Rng rng(42);
  CHECK(rng.NextU64() == 0x15780b2e0c2ec716ULL);
  CHECK(rng.NextU64() == 0x6104d9866d113a7eULL);
  CHECK(rng.NextU64() == 0xae17533239e499a1ULL);
  CHECK(rng.NextU64() == 0xecb8ad4703b360a1ULL);
  Rng uniform(42);
  CHECK(uniform.Uniform() == 0.08386297105988216);
  CHECK(uniform.Uniform() == 0.3789802506626686);
  Rng derived = Rng::Derive(/*run_seed=*/7, "env");
  CHECK(derived.NextU64() == 0xafad4d56ffe6cbb0ULL);
  CHECK(derived.NextU64() == 0x194b244b9686a304ULL);
}

TEST_CASE("Rng with the same seed gives the same stream") {
  Rng a = Rng::Derive(3, "agent"), b = Rng::Derive(3, "agent");
  for (int i = 0; i < 1000; ++i) {
    REQUIRE(a.NextU64() == b.NextU64());
    REQUIRE(a.Normal() == b.Normal());
  }
}

double Correlation(Rng a, Rng b, int n) {
  double sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0;
  for (int i = 0; i < n; ++i) {
    const double x = a.Uniform(), y = b.Uniform();
    sa += x, sb += y, saa += x * x, sbb += y * y, sab += x * y;
  }
  const double cov = sab / n - (sa / n) * (sb / n);
  return cov / std::sqrt((saa / n - sa * sa / n / n) * (sbb / n - sb * sb / n / n));
}

TEST_CASE("Rng streams from different names or seeds differ and are uncorrelated") {
  constexpr int kDraws = 1000000;
  CHECK(std::abs(Correlation(Rng::Derive(0, "env"), Rng::Derive(0, "agent"), kDraws)) < 0.01);
  CHECK(std::abs(Correlation(Rng::Derive(0, "env"), Rng::Derive(1, "env"), kDraws)) < 0.01);
  CHECK(std::abs(Correlation(Rng(5), Rng(5).Fork("child"), kDraws)) < 0.01);
  CHECK(Rng::Derive(0, "env").NextU64() != Rng::Derive(0, "eval").NextU64());
  CHECK(Rng::Derive(0, "env").NextU64() != Rng::Derive(1, "env").NextU64());
}

TEST_CASE("Rng normal draws have the moments of a standard normal") {
  constexpr int kDraws = 1000000;
  Rng rng(11);
  double s1 = 0, s2 = 0, s4 = 0;
  std::vector<double> x(kDraws);
  for (auto& v : x) v = rng.Normal(), s1 += v;
  const double mean = s1 / kDraws;
  for (double v : x) s2 += (v - mean) * (v - mean), s4 += std::pow(v - mean, 4);
  const double var = s2 / kDraws, kurt = (s4 / kDraws) / (var * var);
  // standard errors: mean 1/sqrt(N), variance sqrt(2/N), kurtosis sqrt(24/N)
  CHECK(std::abs(mean) < 5 / std::sqrt(kDraws));
  CHECK(std::abs(var - 1) < 5 * std::sqrt(2.0 / kDraws));
  CHECK(std::abs(kurt - 3) < 5 * std::sqrt(24.0 / kDraws));
}

TEST_CASE("Rng integer and categorical draws follow their distributions") {
  Rng rng(9);
  constexpr int kDraws = 300000;
  std::vector<int> counts(7, 0);
  for (int i = 0; i < kDraws; ++i) ++counts[rng.UniformInt(7)];
  for (int c : counts) CHECK(std::abs(c - kDraws / 7.0) < 5 * std::sqrt(kDraws / 7.0));
  const std::vector<double> probs = {0.1, 0.0, 0.6, 0.3};
  std::vector<int> cat(4, 0);
  for (int i = 0; i < kDraws; ++i) ++cat[rng.Categorical(probs)];
  CHECK(cat[1] == 0);
  for (int k : {0, 2, 3}) {
    const double expected = probs[k] * kDraws;
    CHECK(std::abs(cat[k] - expected) < 5 * std::sqrt(expected * (1 - probs[k])));
  }
}

TEST_CASE("Rng save and load round-trips mid-stream, including the cached normal") {
  Rng rng(21);
  rng.Normal();  // leaves a cached spare
  Writer w;
  rng.Save(w);
  Rng copy(0);
  Reader r(w.bytes(), "test");
  copy.Load(r);
  CHECK(copy == rng);
  for (int i = 0; i < 10; ++i) CHECK(copy.Normal() == rng.Normal());
}

}  // namespace
}  // namespace qwr::core
