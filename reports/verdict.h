// The per-cell verdict of the paper table (issue 23), fixed in code before the campaign's
// remaining cells are merged.
//
// The rule. Ours: the mean, std (n - 1) and n of our final evaluation scores. The paper's: the
// mean and the ± of its Table 1, taken as the std over its 5 runs (the table does not say; with
// the ± a standard error instead, the paper's variance of the mean is ±² rather than ±² / 5;
// the report counts the verdicts that would change). Then
//   diff = ours - paper; se = sqrt(s_ours² / n_ours + s_paper² / n_paper); Welch–Satterthwaite
//   df; t = diff / se; two-sided p; the margin delta = max(0.25 |paper mean|, 100);
//   `lower` / `higher`: the Holm-adjusted p (over every judged cell of the table) < 0.05, by the
//     sign of diff;
//   `reproduced`: otherwise, when the 90 % t-interval of diff lies within [-delta, delta] (two
//     one-sided tests at 5 %);
//   `inconclusive (n = k)`: otherwise.
// Cells with fewer than 2 of our runs are not judged (`pending`).
//
// The claim per env, from our runs only: "QWR-LSE beats AWR" holds when the lower 95 % bound of
// P(QWR > AWR) exceeds 0.5, decided by the exact one-sided Mann–Whitney test of P(QWR > AWR) <=
// 0.5 at 2.5 % (its permutation distribution, mid-ranks for ties): it has honest coverage at
// any n, and cannot hold below 4 runs per label (the smallest p at 3 vs 3 is 1/20).
#ifndef QWR_REPORTS_VERDICT_H_
#define QWR_REPORTS_VERDICT_H_

#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace qwr::reports {

inline constexpr double kVerdictAlpha = 0.05;      // Holm-adjusted two-sided level
inline constexpr double kEquivalenceLevel = 0.90;  // the interval of the equivalence test
inline constexpr double kMarginFraction = 0.25;    // delta = fraction of the paper's mean...
inline constexpr double kMarginFloor = 100.0;      // ...but at least this many return units
inline constexpr int kMinJudgedRuns = 2;           // fewer of our runs: pending

// mean, std (n - 1) and count of a sample
struct Moments {
  double mean = 0.0;
  double sd = 0.0;
  int n = 0;
};
Moments MomentsOf(std::span<const double> x);

// Quantile p of Student's t with df degrees of freedom (bisection on StudentTCdf).
double StudentTQuantile(double p, double df);

// mean ± t_{(1 + confidence) / 2, n - 1} sd / sqrt(n); NaN bounds for n < 2.
struct Interval {
  double lo = 0.0;
  double hi = 0.0;
};
Interval TInterval(const Moments& m, double confidence);

// The mean over tasks of each task's mean (scores[task][run]) with its t-interval: standard error
// sqrt(sum_t s_t² / n_t) / T with Welch–Satterthwaite degrees of freedom; with one task, the
// t-interval of its mean. NaN bounds when a task has fewer than 2 runs.
struct TaskMean {
  double mean = 0.0;
  double df = 0.0;
  Interval ci;
};
TaskMean TaskMeanInterval(const std::vector<std::vector<double>>& scores, double confidence);

// ours - paper with Welch's test from the summary statistics.
struct PaperComparison {
  double diff = 0.0;
  double se = 0.0;
  double df = 0.0;
  double t = 0.0;
  double p = 1.0;      // two-sided
  double delta = 0.0;  // the margin
  Interval ci95;       // the 95 % t-interval of diff (shown)
  Interval ci90;       // the 90 % t-interval of diff (the equivalence test)
};
// `paper_spread_is_se`: read the paper's ± as a standard error instead of a std.
PaperComparison CompareWithPaper(const Moments& ours, const Moments& paper,
                                 bool paper_spread_is_se = false);

// diff ± t_{(1 + confidence) / 2, df} se of a comparison (Welch's interval of the difference).
Interval DifferenceInterval(const PaperComparison& c, double confidence);

// The margin delta for a paper mean.
double VerdictMargin(double paper_mean);

// Holm's step-down adjusted p-values, in the input order.
std::vector<double> HolmAdjust(std::span<const double> p);

enum class PaperVerdict { kLower, kHigher, kReproduced, kInconclusive };
PaperVerdict DecidePaperVerdict(const PaperComparison& c, double holm_p);
// "lower", "higher", "reproduced", "inconclusive (n = 3)"
std::string PaperVerdictText(PaperVerdict v, int n);

// The claim "x beats y" from our runs only (see the header comment).
struct ClaimResult {
  double p_improve = 0.0;  // P(X > Y), ties 0.5
  double p_value = 1.0;    // exact one-sided Mann–Whitney p of P(X > Y) <= 0.5
  bool holds = false;      // p_value < 0.025
};
// the exact one-sided p-value: P(U >= u_observed) under exchangeability
double ExactMannWhitneyP(std::span<const double> x, std::span<const double> y);
ClaimResult JudgeClaim(std::span<const double> x, std::span<const double> y);

}  // namespace qwr::reports

#endif  // QWR_REPORTS_VERDICT_H_
