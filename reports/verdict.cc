#include "reports/verdict.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "reports/cells.h"
#include "reports/statistics.h"

namespace qwr::reports {
namespace {}  // namespace

Moments MomentsOf(std::span<const double> x) {
  return {Mean(x), StdDev(x), static_cast<int>(x.size())};
}

double StudentTQuantile(double p, double df) {
  if (!(p > 0.0 && p < 1.0) || !(df > 0.0)) return kNaN;
  double lo = -1e6, hi = 1e6;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (StudentTCdf(mid, df) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

Interval TInterval(const Moments& m, double confidence) {
  if (m.n < 2) return {kNaN, kNaN};
  const double h = StudentTQuantile(0.5 + confidence / 2.0, m.n - 1) * m.sd /
                   std::sqrt(static_cast<double>(m.n));
  return {m.mean - h, m.mean + h};
}

TaskMean TaskMeanInterval(const std::vector<std::vector<double>>& scores, double confidence) {
  TaskMean out;
  if (scores.empty()) return {kNaN, kNaN, {kNaN, kNaN}};
  const double tasks = static_cast<double>(scores.size());
  double mean = 0.0, var = 0.0, denom = 0.0;
  bool defined = true;
  for (const std::vector<double>& task : scores) {
    const Moments m = MomentsOf(task);
    mean += m.mean / tasks;
    if (m.n < 2) {
      defined = false;
      continue;
    }
    const double v = m.sd * m.sd / m.n;  // the variance of the task's mean
    var += v;
    denom += v * v / (m.n - 1);
  }
  out.mean = mean;
  if (!defined) {
    out.df = kNaN;
    out.ci = {kNaN, kNaN};
  } else if (var == 0.0) {
    // no spread in any task: the t-interval is the point
    out.df = kNaN;
    out.ci = {mean, mean};
  } else {
    out.df = var * var / denom;
    const double h = StudentTQuantile(0.5 + confidence / 2.0, out.df) * std::sqrt(var) / tasks;
    out.ci = {mean - h, mean + h};
  }
  return out;
}

Interval DifferenceInterval(const PaperComparison& c, double confidence) {
  if (c.se == 0.0) return {c.diff, c.diff};
  const double h = StudentTQuantile(0.5 + confidence / 2.0, c.df) * c.se;
  return {c.diff - h, c.diff + h};
}

double VerdictMargin(double paper_mean) {
  return std::max(kMarginFraction * std::fabs(paper_mean), kMarginFloor);
}

PaperComparison CompareWithPaper(const Moments& ours, const Moments& paper,
                                 bool paper_spread_is_se) {
  PaperComparison c;
  c.diff = ours.mean - paper.mean;
  c.delta = VerdictMargin(paper.mean);
  const double vo = ours.sd * ours.sd / ours.n;
  const double vp = paper_spread_is_se ? paper.sd * paper.sd : paper.sd * paper.sd / paper.n;
  c.se = std::sqrt(vo + vp);
  const double denom = vo * vo / (ours.n - 1) + vp * vp / (paper.n - 1);
  c.df = denom > 0.0 ? (vo + vp) * (vo + vp) / denom : kNaN;
  if (c.se == 0.0) {
    // no spread on either side: the difference is exact
    c.t = c.diff == 0.0 ? 0.0 : std::copysign(std::numeric_limits<double>::infinity(), c.diff);
    c.p = c.diff == 0.0 ? 1.0 : 0.0;
    c.ci95 = c.ci90 = {c.diff, c.diff};
    return c;
  }
  c.t = c.diff / c.se;
  c.p = 2.0 * (1.0 - StudentTCdf(std::fabs(c.t), c.df));
  const double h95 = StudentTQuantile(0.975, c.df) * c.se;
  const double h90 = StudentTQuantile(0.5 + kEquivalenceLevel / 2.0, c.df) * c.se;
  c.ci95 = {c.diff - h95, c.diff + h95};
  c.ci90 = {c.diff - h90, c.diff + h90};
  return c;
}

std::vector<double> HolmAdjust(std::span<const double> p) {
  const size_t m = p.size();
  std::vector<size_t> order(m);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return p[a] < p[b]; });
  std::vector<double> out(m);
  double running = 0.0;
  for (size_t k = 0; k < m; ++k) {
    const double adj = std::min(1.0, static_cast<double>(m - k) * p[order[k]]);
    running = std::max(running, adj);
    out[order[k]] = running;
  }
  return out;
}

PaperVerdict DecidePaperVerdict(const PaperComparison& c, double holm_p) {
  if (holm_p < kVerdictAlpha) return c.diff < 0.0 ? PaperVerdict::kLower : PaperVerdict::kHigher;
  if (c.ci90.lo >= -c.delta && c.ci90.hi <= c.delta) return PaperVerdict::kReproduced;
  return PaperVerdict::kInconclusive;
}

std::string PaperVerdictText(PaperVerdict v, int n) {
  switch (v) {
    case PaperVerdict::kLower:
      return "lower";
    case PaperVerdict::kHigher:
      return "higher";
    case PaperVerdict::kReproduced:
      return "reproduced";
    case PaperVerdict::kInconclusive:
      break;
  }
  return fmt::format("inconclusive (n = {})", n);
}

double ExactMannWhitneyP(std::span<const double> x, std::span<const double> y) {
  const size_t n1 = x.size(), n = x.size() + y.size();
  if (x.empty() || y.empty()) return kNaN;
  // doubled mid-ranks of the pooled sample (integers)
  std::vector<double> pooled(x.begin(), x.end());
  pooled.insert(pooled.end(), y.begin(), y.end());
  std::vector<size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return pooled[a] < pooled[b]; });
  std::vector<int> rank2(n);
  for (size_t i = 0; i < n;) {
    size_t j = i;
    while (j + 1 < n && pooled[order[j + 1]] == pooled[order[i]]) ++j;
    for (size_t k = i; k <= j; ++k) rank2[order[k]] = static_cast<int>(i + j + 2);  // 2 × mid-rank
    i = j + 1;
  }
  int observed = 0;
  for (size_t i = 0; i < n1; ++i) observed += rank2[i];
  // count[k][s]: subsets of size k with doubled rank sum s (every subset equally likely)
  const int max_sum = std::accumulate(rank2.begin(), rank2.end(), 0);
  std::vector<std::vector<double>> count(n1 + 1, std::vector<double>(max_sum + 1, 0.0));
  count[0][0] = 1.0;
  for (size_t i = 0; i < n; ++i) {
    for (size_t k = std::min(n1, i + 1); k >= 1; --k) {
      for (int s = max_sum; s >= rank2[i]; --s) count[k][s] += count[k - 1][s - rank2[i]];
    }
  }
  double total = 0.0, tail = 0.0;
  for (int s = 0; s <= max_sum; ++s) {
    total += count[n1][s];
    if (s >= observed) tail += count[n1][s];
  }
  return tail / total;
}

ClaimResult JudgeClaim(std::span<const double> x, std::span<const double> y) {
  ClaimResult r;
  r.p_improve = MannWhitneyProbability(x, y);
  r.p_value = ExactMannWhitneyP(x, y);
  r.holds = r.p_value < 0.025;
  return r;
}

}  // namespace qwr::reports
