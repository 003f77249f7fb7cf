// Statistics for RL reports, after rliable (Agarwal et al., NeurIPS 2021) and Henderson et al.
// (2018): robust aggregates, stratified bootstrap CIs, probability of improvement, performance
// profiles, Welch's t-test, curve resampling.
//
// Definitions (all stated so that a reader can recompute every number):
//   quantile q of n sorted values x: h = (n - 1) q, x[floor h] + (h - floor h) (x[ceil h] -
//     x[floor h]) — linear interpolation, numpy's default ("linear", type 7 of Hyndman & Fan).
//   std: sample standard deviation with n - 1 in the denominator (NaN for n < 2).
//   IQM: the 25 % trimmed mean of all runs × tasks pooled: sort, drop floor(0.25 n) values at
//     each end, average the rest (scipy.stats.trim_mean(x, 0.25), as rliable).
//   median / mean aggregate: median / mean over tasks of the per-task mean (rliable).
//   optimality gap: gamma - mean(min(x, gamma)) over all runs × tasks pooled, gamma = 1.
//   stratified bootstrap: each replicate resamples, with replacement, n_t runs within each task t
//     (never across tasks); the CI is the percentile interval of the replicates.
//   probability of improvement P(X > Y): per task U / (n_x n_y) with U the Mann–Whitney count of
//     pairs x > y, ties counting 0.5; averaged over tasks.
//   performance profile at tau: per task the fraction of runs with score > tau, averaged over
//     tasks.
//   Welch's t-test: t = (mean_x - mean_y) / sqrt(v_x/n_x + v_y/n_y), Welch–Satterthwaite df,
//     two-sided p = I_{df/(df+t^2)}(df/2, 1/2) (regularized incomplete beta).
#ifndef QWR_REPORTS_STATISTICS_H_
#define QWR_REPORTS_STATISTICS_H_

#include <functional>
#include <span>
#include <string_view>
#include <vector>

#include "core/rng.h"

namespace qwr::reports {

// Scores of one method: scores[task][run]; tasks may have different numbers of runs.
using TaskScores = std::vector<std::vector<double>>;

// A point estimate with a confidence interval.
struct Estimate {
  double point = 0.0;
  double lo = 0.0;
  double hi = 0.0;
};

// Mean (NaN for no values).
double Mean(std::span<const double> x);
// Sample standard deviation, n - 1 in the denominator (NaN for n < 2).
double StdDev(std::span<const double> x);
// Quantile q in [0, 1] with linear interpolation (numpy's default); NaN for no values.
double Quantile(std::span<const double> x, double q);
// The 0.5 quantile.
double Median(std::span<const double> x);
// scipy.stats.trim_mean: drop floor(proportion · n) values at each end after sorting.
double TrimmedMean(std::span<const double> x, double proportion);
// Interquartile mean: TrimmedMean(x, 0.25).
double Iqm(std::span<const double> x);
// gamma - mean(min(x, gamma)).
double OptimalityGap(std::span<const double> x, double gamma = 1.0);
// (score - random) / (reference - random).
double NormalizeScore(double score, double random, double reference);

// The aggregates of rliable.
enum class Aggregate { kIqm, kMedian, kMean, kOptimalityGap };
// "IQM", "Median", "Mean", "Optimality gap".
std::string_view AggregateName(Aggregate aggregate);
// The aggregate of scores[task][run] (see the header comment for each definition).
double AggregateScores(const TaskScores& scores, Aggregate aggregate);

// One stratified bootstrap replicate: n_t runs drawn with replacement within each task t.
TaskScores StratifiedResample(const TaskScores& scores, core::Rng& rng);
// Percentile interval [(1 - confidence)/2, (1 + confidence)/2] of `replicates` (Quantile).
Estimate PercentileInterval(double point, std::vector<double> replicates, double confidence);
// statistic(scores) with a stratified-bootstrap percentile CI from `reps` replicates.
Estimate StratifiedBootstrap(const TaskScores& scores,
                             const std::function<double(const TaskScores&)>& statistic, int reps,
                             core::Rng& rng, double confidence = 0.95);
// AggregateScores with its stratified-bootstrap CI.
Estimate BootstrapAggregate(const TaskScores& scores, Aggregate aggregate, int reps, core::Rng& rng,
                            double confidence = 0.95);

// Mann–Whitney U / (n_x n_y): the probability that a random x beats a random y, ties 0.5.
double MannWhitneyProbability(std::span<const double> x, std::span<const double> y);
// The mean over tasks of MannWhitneyProbability; x and y have the same tasks in the same order.
double ProbabilityOfImprovement(const TaskScores& x, const TaskScores& y);
// ProbabilityOfImprovement with a CI: each replicate resamples x and y within each task.
Estimate BootstrapProbabilityOfImprovement(const TaskScores& x, const TaskScores& y, int reps,
                                           core::Rng& rng, double confidence = 0.95);

// A performance profile: fraction[i] at tau[i], with a pointwise bootstrap band [lo, hi].
struct Profile {
  std::vector<double> tau;
  std::vector<double> fraction;
  std::vector<double> lo;
  std::vector<double> hi;
};
// The mean over tasks of the fraction of runs with score > tau.
double ProfileFraction(const TaskScores& scores, double tau);
// The profile over `taus` with stratified-bootstrap bands (the same replicates for every tau).
Profile PerformanceProfile(const TaskScores& scores, std::span<const double> taus, int reps,
                           core::Rng& rng, double confidence = 0.95);

// Welch's unequal-variance t-test.
struct WelchResult {
  double t = 0.0;   // NaN when both samples have zero variance
  double df = 0.0;  // Welch–Satterthwaite degrees of freedom
  double p = 0.0;   // two-sided p-value (1 when the means are equal and variances zero)
};
// Welch's t-test of mean(x) = mean(y); both samples need n >= 2.
WelchResult WelchTTest(std::span<const double> x, std::span<const double> y);
// I_x(a, b), the regularized incomplete beta function (continued fraction, modified Lentz).
double RegularizedIncompleteBeta(double a, double b, double x);
// The CDF of Student's t distribution with df degrees of freedom.
double StudentTCdf(double t, double df);
// mean(x) - mean(y) with a percentile CI, resampling x and y independently.
Estimate BootstrapMeanDifference(std::span<const double> x, std::span<const double> y, int reps,
                                 core::Rng& rng, double confidence = 0.95);

// n evenly spaced points from lo to hi inclusive (one point lo when n == 1 or lo == hi).
std::vector<double> LinearGrid(double lo, double hi, int n);
// y(x) interpolated linearly onto `grid`; NaN at grid points before x.front() or after x.back()
// (no extrapolation). x must be non-decreasing; at repeated x the later y wins.
std::vector<double> ResampleCurve(std::span<const double> x, std::span<const double> y,
                                  std::span<const double> grid);

// The mean over runs of curves[run][point] (NaN = run has no value there) with a pointwise
// percentile band from resampling runs with replacement; n[point] runs contribute to each point.
struct CurveBand {
  std::vector<double> mean;
  std::vector<double> lo;
  std::vector<double> hi;
  std::vector<int> n;
};
CurveBand BootstrapMeanCurve(const std::vector<std::vector<double>>& curves, int reps,
                             core::Rng& rng, double confidence = 0.95);

}  // namespace qwr::reports

#endif  // QWR_REPORTS_STATISTICS_H_
