// Statistics against independent values: hand-checked small cases and constants printed by
// tests/reports/golden.py (numpy; the Welch p-value by numerical integration of the t density).
#include "reports/statistics.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <vector>

#include "core/rng.h"

namespace qwr::reports {
namespace {

using Catch::Detail::Approx;

TEST_CASE("Quantiles interpolate linearly between order statistics like numpy") {
  const std::vector<double> z = {3.0, -1.0, 7.5, 2.0, 2.0, 10.0, 4.0};
  // golden.py: np.quantile(z, 0.10 / 0.25 / 0.90)
  CHECK(Quantile(z, 0.10) == Approx(0.8));
  CHECK(Quantile(z, 0.25) == Approx(2.0));
  CHECK(Quantile(z, 0.90) == Approx(8.5));
  CHECK(Quantile(z, 0.0) == -1.0);
  CHECK(Quantile(z, 1.0) == 10.0);
  CHECK(Median(z) == 3.0);
  // hand: sorted {1, 2, 3, 4}, h = 1.5 → 2.5
  CHECK(Median(std::vector<double>{4, 1, 3, 2}) == 2.5);
}

TEST_CASE("The standard deviation divides by n - 1") {
  CHECK(StdDev(std::vector<double>{3.0, -1.0, 7.5, 2.0, 2.0, 10.0, 4.0}) ==
        Approx(3.70167272356444));
  // hand: {1, 3}: mean 2, squares 1 + 1, / 1 → sqrt 2
  CHECK(StdDev(std::vector<double>{1.0, 3.0}) == Approx(std::sqrt(2.0)));
  CHECK(std::isnan(StdDev(std::vector<double>{1.0})));
}

TEST_CASE("The IQM is scipy's 25 percent trimmed mean") {
  // n = 7 drops floor(1.75) = 1 value at each end: golden.py gives 3.7
  CHECK(Iqm(std::vector<double>{3.0, -1.0, 7.5, 2.0, 2.0, 10.0, 4.0}) == Approx(3.7));
  // n = 8 drops 2 at each end: mean of {3, 4, 5, 6}
  CHECK(Iqm(std::vector<double>{8, 1, 7, 2, 6, 3, 5, 4}) == Approx(4.5));
  // n = 3 drops none
  CHECK(Iqm(std::vector<double>{1, 2, 9}) == Approx(4.0));
}

TEST_CASE("Aggregates pool runs for the IQM and average task means for median and mean") {
  const TaskScores s = {{0.0, 1.0, 2.0, 3.0}, {10.0, 10.0}, {4.0}};
  // pooled {0,1,2,3,4,10,10}: drop 1 each end → mean {1,2,3,4,10} = 4
  CHECK(AggregateScores(s, Aggregate::kIqm) == Approx(4.0));
  // task means {1.5, 10, 4}
  CHECK(AggregateScores(s, Aggregate::kMean) == Approx(15.5 / 3.0));
  CHECK(AggregateScores(s, Aggregate::kMedian) == Approx(4.0));
  // optimality gap: 1 - mean(min(x, 1)) over 7 pooled values: (0 + 1 + 1 + 1 + 1 + 1 + 1) / 7
  CHECK(AggregateScores(s, Aggregate::kOptimalityGap) == Approx(1.0 - 6.0 / 7.0));
  CHECK(NormalizeScore(55.0, 10.0, 100.0) == Approx(0.5));
}

TEST_CASE("The Mann-Whitney probability counts ties as one half") {
  // pairs x > y: 1 beats 0; 2 beats 0 and ties 2 twice; 3 beats all → (1 + 2 + 3) / 9
  CHECK(MannWhitneyProbability(std::vector<double>{1, 2, 3}, std::vector<double>{2, 2, 0}) ==
        Approx(6.0 / 9.0));
  CHECK(MannWhitneyProbability(std::vector<double>{5, 5}, std::vector<double>{5}) == 0.5);
  // averaged over tasks: 1 on the first, 0 on the second
  CHECK(ProbabilityOfImprovement({{2.0}, {0.0}}, {{1.0}, {1.0}}) == Approx(0.5));
}

TEST_CASE("The regularized incomplete beta function matches closed forms") {
  for (double x : {0.01, 0.3, 0.5, 0.77, 0.99}) {
    CHECK(RegularizedIncompleteBeta(1.0, 1.0, x) == Approx(x));
    CHECK(RegularizedIncompleteBeta(3.0, 1.0, x) == Approx(x * x * x));
    // I_x(1, b) = 1 - (1 - x)^b
    CHECK(RegularizedIncompleteBeta(1.0, 4.5, x) == Approx(1.0 - std::pow(1.0 - x, 4.5)));
    // I_x(2, 2) = 3x^2 - 2x^3
    CHECK(RegularizedIncompleteBeta(2.0, 2.0, x) == Approx(3 * x * x - 2 * x * x * x));
  }
}

TEST_CASE("The Student t CDF matches the Cauchy and the two-degree closed forms") {
  for (double t : {-30.0, -2.5, -0.3, 0.0, 0.7, 4.0}) {
    CHECK(StudentTCdf(t, 1.0) == Approx(0.5 + std::atan(t) / std::numbers::pi).margin(1e-12));
    CHECK(StudentTCdf(t, 2.0) == Approx(0.5 + t / (2.0 * std::sqrt(2.0 + t * t))).margin(1e-12));
  }
}

TEST_CASE("Welch's t-test gives numpy's t and df and the integrated p-value") {
  const std::vector<double> x = {1.2, 2.3, 3.1, 4.8, 5.0};
  const std::vector<double> y = {2.0, 2.9, 3.5, 4.1, 6.2, 7.7};
  const WelchResult w = WelchTTest(x, y);
  CHECK(w.t == Approx(-0.983288762523036).epsilon(1e-12));
  CHECK(w.df == Approx(8.95196932801839).epsilon(1e-12));
  CHECK(w.p == Approx(0.351292368364049).epsilon(1e-9));
  // symmetric in the order of the samples up to the sign of t
  const WelchResult v = WelchTTest(y, x);
  CHECK(v.t == Approx(-w.t));
  CHECK(v.p == Approx(w.p));
}

TEST_CASE("Welch's t-test of two constant samples is defined without dividing by zero") {
  const WelchResult same = WelchTTest(std::vector<double>{1, 1}, std::vector<double>{1, 1, 1});
  CHECK(std::isnan(same.t));
  CHECK(same.p == 1.0);
  const WelchResult apart = WelchTTest(std::vector<double>{1, 1}, std::vector<double>{2, 2});
  CHECK(apart.p == 0.0);
}

TEST_CASE("Curves are interpolated onto the grid and never extrapolated") {
  const std::vector<double> x = {0, 10, 20}, y = {0, 1, 3};
  const std::vector<double> grid = {-5, 0, 5, 10, 15, 20, 25};
  const std::vector<double> r = ResampleCurve(x, y, grid);
  REQUIRE(r.size() == grid.size());
  CHECK(std::isnan(r[0]));
  CHECK(r[1] == 0.0);
  CHECK(r[2] == Approx(0.5));
  CHECK(r[3] == 1.0);
  CHECK(r[4] == Approx(2.0));
  CHECK(r[5] == 3.0);
  CHECK(std::isnan(r[6]));
  const std::vector<double> g = LinearGrid(0.0, 1.0, 5);
  CHECK(g == std::vector<double>{0.0, 0.25, 0.5, 0.75, 1.0});
}

TEST_CASE("The mean curve averages only the runs that reach a point") {
  const double nan = std::nan("");
  core::Rng rng(/*seed=*/5);
  const CurveBand b = BootstrapMeanCurve({{1.0, 2.0, 3.0}, {3.0, 4.0, nan}}, /*reps=*/200, rng);
  CHECK(b.mean[0] == Approx(2.0));
  CHECK(b.mean[1] == Approx(3.0));
  CHECK(b.mean[2] == Approx(3.0));
  CHECK(b.n == std::vector<int>{2, 2, 1});
  // a band from resampling two runs lies between the two runs' values
  CHECK(b.lo[0] >= 1.0);
  CHECK(b.hi[0] <= 3.0);
  CHECK(b.lo[2] == 3.0);
  CHECK(b.hi[2] == 3.0);
}

TEST_CASE("Stratified bootstrap CIs of the mean cover the true mean about 95 percent of the time") {
  // 3 tasks with known means, 10 runs each from N(mu_t, sd_t); 200 data sets, 2000 reps each
  const std::vector<double> mu = {0.0, 2.0, -1.0}, sd = {1.0, 0.5, 2.0};
  const double truth = (0.0 + 2.0 - 1.0) / 3.0;
  core::Rng data_rng(/*seed=*/11);
  core::Rng boot_rng(/*seed=*/12);
  int covered = 0;
  constexpr int kDataSets = 200;
  for (int k = 0; k < kDataSets; ++k) {
    TaskScores s(3);
    for (int t = 0; t < 3; ++t) {
      for (int r = 0; r < 10; ++r) s[t].push_back(mu[t] + sd[t] * data_rng.Normal());
    }
    const Estimate e = BootstrapAggregate(s, Aggregate::kMean, /*reps=*/2000, boot_rng);
    CHECK(e.lo <= e.point);
    CHECK(e.point <= e.hi);
    covered += (e.lo <= truth && truth <= e.hi) ? 1 : 0;
  }
  // binomial sd at 200 trials is 1.5 %; percentile intervals at n = 10 per task run slightly
  // narrow, hence the asymmetric tolerance
  const double coverage = static_cast<double>(covered) / kDataSets;
  CHECK(coverage >= 0.88);
  CHECK(coverage <= 0.99);
}

TEST_CASE("With one task the bootstrap still resamples runs") {
  // rliable issue 20: a single task must not collapse the CI to a point
  core::Rng rng(/*seed=*/3);
  const Estimate e = BootstrapAggregate({{0.0, 1.0, 2.0, 3.0, 4.0}}, Aggregate::kMean,
                                        /*reps=*/2000, rng);
  CHECK(e.point == Approx(2.0));
  CHECK(e.lo < 1.5);
  CHECK(e.hi > 2.5);
  CHECK(e.lo >= 0.0);
  CHECK(e.hi <= 4.0);
}

TEST_CASE("The same bootstrap seed gives the same interval") {
  const TaskScores s = {{0.1, 0.5, 0.9}, {0.3, 0.2}};
  core::Rng a(/*seed=*/9), b(/*seed=*/9);
  const Estimate x = BootstrapAggregate(s, Aggregate::kIqm, /*reps=*/500, a);
  const Estimate y = BootstrapAggregate(s, Aggregate::kIqm, /*reps=*/500, b);
  CHECK(x.lo == y.lo);
  CHECK(x.hi == y.hi);
}

TEST_CASE("Performance profiles count runs strictly above tau, averaged over tasks") {
  const TaskScores s = {{0.0, 0.5, 1.0, 1.5}, {2.0, 2.0}};
  core::Rng rng(/*seed=*/1);
  const std::vector<double> taus = {0.0, 0.5, 1.9, 2.0};
  const Profile p = PerformanceProfile(s, taus, /*reps=*/300, rng);
  // tau 0: (3/4 + 1) / 2; tau 0.5: (2/4 + 1) / 2; tau 1.9: (0 + 1) / 2; tau 2: 0
  CHECK(p.fraction[0] == Approx(0.875));
  CHECK(p.fraction[1] == Approx(0.75));
  CHECK(p.fraction[2] == Approx(0.5));
  CHECK(p.fraction[3] == 0.0);
  for (size_t i = 0; i < taus.size(); ++i) {
    CHECK(p.lo[i] <= p.fraction[i]);
    CHECK(p.fraction[i] <= p.hi[i]);
  }
}

TEST_CASE("The probability of improvement of a clearly better method has a CI near one") {
  core::Rng rng(/*seed=*/2);
  const Estimate e = BootstrapProbabilityOfImprovement({{5, 6, 7}, {8, 9}}, {{1, 2, 3}, {0, 1}},
                                                       /*reps=*/2000, rng);
  CHECK(e.point == 1.0);
  CHECK(e.lo == 1.0);
  CHECK(e.hi == 1.0);
}

TEST_CASE("The bootstrap CI of a difference of means contains the observed difference") {
  core::Rng rng(/*seed=*/4);
  const std::vector<double> x = {10, 12, 11, 13}, y = {1, 2, 3};
  const Estimate d = BootstrapMeanDifference(x, y, /*reps=*/2000, rng);
  CHECK(d.point == Approx(11.5 - 2.0));
  CHECK(d.lo <= d.point);
  CHECK(d.hi >= d.point);
  // extremes: min(x) - max(y) = 7 and max(x) - min(y) = 12
  CHECK(d.lo >= 7.0);
  CHECK(d.hi <= 12.0);
}

}  // namespace
}  // namespace qwr::reports
