// The paper-table verdict (reports/verdict.h) against golden_verdict.py (numpy): Welch's test
// from summary statistics, t quantiles, Holm's correction, one case of each verdict, and the
// exact Mann–Whitney test of the claim.
#include "reports/verdict.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

namespace qwr::reports {
namespace {

using Catch::Detail::Approx;

TEST_CASE("Student t quantiles match an independent integration") {
  CHECK(StudentTQuantile(0.975, 4) == Approx(2.7764451051977836));
  CHECK(StudentTQuantile(0.975, 2) == Approx(4.302652729749461));
  CHECK(StudentTQuantile(0.025, 4) == Approx(-2.7764451051977836));
  CHECK(std::isnan(StudentTQuantile(1.0, 4)));
}

TEST_CASE("A t-interval of the mean is mean ± t sd / sqrt(n) and undefined at n = 1") {
  const Interval i = TInterval({10.0, 2.0, 5}, 0.95);
  CHECK(i.lo == Approx(10.0 - 2.7764451051977836 * 2.0 / std::sqrt(5.0)));
  CHECK(i.hi == Approx(10.0 + 2.7764451051977836 * 2.0 / std::sqrt(5.0)));
  CHECK(std::isnan(TInterval({10.0, 0.0, 1}, 0.95).lo));
}

TEST_CASE("The mean over tasks has a Welch-Satterthwaite t-interval, one task its own") {
  // one task: the t-interval of its mean
  const std::vector<double> x = {1.0, 2.0, 4.0};
  const TaskMean one = TaskMeanInterval({x}, 0.95);
  const Interval t = TInterval(MomentsOf(x), 0.95);
  CHECK(one.mean == Approx(7.0 / 3.0));
  CHECK(one.df == Approx(2.0));
  CHECK(one.ci.lo == Approx(t.lo));
  CHECK(one.ci.hi == Approx(t.hi));
  // two tasks {1, 2, 3} and {10, 20}: variances of the means 1/3 and 25, mean (2 + 15) / 2
  const TaskMean two = TaskMeanInterval({{1.0, 2.0, 3.0}, {10.0, 20.0}}, 0.90);
  const double v = 1.0 / 3.0 + 25.0, df = v * v / ((1.0 / 9.0) / 2.0 + 625.0 / 1.0);
  CHECK(two.mean == Approx(8.5));
  CHECK(two.df == Approx(df));
  CHECK(two.ci.hi - two.mean == Approx(StudentTQuantile(0.95, df) * std::sqrt(v) / 2.0));
  CHECK(two.mean - two.ci.lo == Approx(two.ci.hi - two.mean));
  // a task of one run: no interval; no spread anywhere: the point
  CHECK(std::isnan(TaskMeanInterval({{1.0, 2.0}, {3.0}}, 0.95).ci.lo));
  const TaskMean flat = TaskMeanInterval({{2.0, 2.0}, {4.0, 4.0}}, 0.95);
  CHECK(flat.ci.lo == 3.0);
  CHECK(flat.ci.hi == 3.0);
}

TEST_CASE("0 ± 50 (n = 5) against the paper's 1758 ± 735 is lower, never reproduced") {
  const PaperComparison c = CompareWithPaper({0.0, 50.0, 5}, {1758.0, 735.0, 5});
  // golden_verdict.py
  CHECK(c.diff == -1758.0);
  CHECK(c.se == Approx(329.46168214224855));
  CHECK(c.df == Approx(4.037020818541836));
  CHECK(c.t == Approx(-5.3359771265933285));
  CHECK(c.p == Approx(0.005788781918817154).epsilon(1e-6));
  CHECK(c.ci90.lo == Approx(-2458.515305513658));
  CHECK(c.ci90.hi == Approx(-1057.484694486342));
  CHECK(c.ci95.lo == Approx(-2669.4335356044153));
  CHECK(c.delta == Approx(0.25 * 1758.0));
  const PaperVerdict v = DecidePaperVerdict(c, HolmAdjust(std::vector<double>{c.p})[0]);
  CHECK(v != PaperVerdict::kReproduced);
  CHECK(v == PaperVerdict::kLower);
  // with 31 other cells of p = 1 the Holm factor is 32: p = 0.185, not lower, still not
  // reproduced (the 90 % interval is far outside ±439.5)
  std::vector<double> p(32, 1.0);
  p[0] = c.p;
  const double holm = HolmAdjust(p)[0];
  CHECK(holm == Approx(32 * 0.005788781918817154).epsilon(1e-6));
  CHECK(DecidePaperVerdict(c, holm) == PaperVerdict::kInconclusive);
  CHECK(PaperVerdictText(PaperVerdict::kInconclusive, 5) == "inconclusive (n = 5)");
}

TEST_CASE("Each verdict has a case: reproduced, higher, inconclusive") {
  // 1200 ± 100 against 1197 ± 175: the 90 % interval [-170.4, 176.4] lies within ±299.25
  const PaperComparison same = CompareWithPaper({1200.0, 100.0, 5}, {1197.0, 175.0, 5});
  CHECK(same.df == Approx(6.36055701919458));
  CHECK(same.ci90.lo == Approx(-170.3936802030978));
  CHECK(same.ci90.hi == Approx(176.3936802030978));
  CHECK(same.p == Approx(0.9744697300889537).epsilon(1e-6));
  CHECK(DecidePaperVerdict(same, same.p) == PaperVerdict::kReproduced);
  // 3000 ± 100: p = 5.5e-7
  const PaperComparison high = CompareWithPaper({3000.0, 100.0, 5}, {1197.0, 175.0, 5});
  CHECK(high.p == Approx(5.542782119949408e-07).epsilon(1e-3));
  CHECK(DecidePaperVerdict(high, high.p) == PaperVerdict::kHigher);
  // 900 ± 600 (n = 3): neither different nor within the margin
  const PaperComparison wide = CompareWithPaper({900.0, 600.0, 3}, {1197.0, 175.0, 5});
  CHECK(wide.p == Approx(0.4837840253232575).epsilon(1e-6));
  CHECK(wide.ci90.lo == Approx(-1270.758793796755));
  CHECK(DecidePaperVerdict(wide, wide.p) == PaperVerdict::kInconclusive);
  CHECK(PaperVerdictText(DecidePaperVerdict(wide, wide.p), 3) == "inconclusive (n = 3)");
}

TEST_CASE("The margin is a quarter of the paper's mean, at least 100") {
  CHECK(VerdictMargin(1758.0) == 439.5);
  CHECK(VerdictMargin(110.0) == 100.0);
  CHECK(VerdictMargin(-14.0) == 100.0);
}

TEST_CASE("Reading the paper's ± as a standard error widens the interval by sqrt(5)") {
  const PaperComparison sd = CompareWithPaper({1200.0, 0.0, 5}, {1197.0, 175.0, 5});
  const PaperComparison se = CompareWithPaper({1200.0, 0.0, 5}, {1197.0, 175.0, 5}, true);
  CHECK(sd.se == Approx(175.0 / std::sqrt(5.0)));
  CHECK(se.se == Approx(175.0));
}

TEST_CASE("Holm's adjustment is step-down and monotone, in the input order") {
  // hand-worked: sorted 0.01, 0.02, 0.04 → 3 × 0.01, 2 × 0.02, 1 × 0.04 = 0.03, 0.04, 0.04
  const std::vector<double> adj = HolmAdjust(std::vector<double>{0.04, 0.01, 0.02});
  CHECK(adj[0] == Approx(0.04));
  CHECK(adj[1] == Approx(0.03));
  CHECK(adj[2] == Approx(0.04));
  // monotone: 0.02, 0.021 with m = 2 → 0.04, max(0.04, 0.021) = 0.04; capped at 1
  const std::vector<double> cap = HolmAdjust(std::vector<double>{0.6, 0.7});
  CHECK(cap[0] == 1.0);
  CHECK(cap[1] == 1.0);
}

TEST_CASE("The claim uses the exact Mann-Whitney tail and cannot hold at 3 runs per label") {
  // golden_verdict.py enumerates every split
  CHECK(ExactMannWhitneyP(std::vector<double>{5, 6, 7, 8, 9},
                          std::vector<double>{1, 2, 3, 4, 10}) == Approx(19.0 / 252.0));
  CHECK(ExactMannWhitneyP(std::vector<double>{5, 6, 7, 8}, std::vector<double>{1, 2, 3, 4}) ==
        Approx(1.0 / 70.0));
  CHECK(ExactMannWhitneyP(std::vector<double>{1, 2, 2, 3}, std::vector<double>{2, 0, 1}) ==
        Approx(7.0 / 35.0));
  const ClaimResult three = JudgeClaim(std::vector<double>{5, 6, 7}, std::vector<double>{1, 2, 3});
  CHECK(three.p_improve == 1.0);
  CHECK(three.p_value == Approx(0.05));
  CHECK_FALSE(three.holds);  // every QWR run above every AWR run, and still not shown
  CHECK(JudgeClaim(std::vector<double>{5, 6, 7, 8}, std::vector<double>{1, 2, 3, 4}).holds);
  CHECK_FALSE(
      JudgeClaim(std::vector<double>{5, 6, 7, 8, 9}, std::vector<double>{1, 2, 3, 4, 10}).holds);
}

}  // namespace
}  // namespace qwr::reports
