#include "reports/statistics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "core/error.h"
#include "reports/cells.h"

namespace qwr::reports {
namespace {

std::vector<double> Sorted(std::span<const double> x) {
  std::vector<double> v(x.begin(), x.end());
  std::sort(v.begin(), v.end());
  return v;
}

// quantile of already sorted values
double SortedQuantile(const std::vector<double>& v, double q) {
  if (v.empty()) return kNaN;
  const double h = (static_cast<double>(v.size()) - 1.0) * q;
  const size_t lo = static_cast<size_t>(std::floor(h));
  const size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (h - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

std::vector<double> Pooled(const TaskScores& scores) {
  std::vector<double> all;
  for (const auto& task : scores) all.insert(all.end(), task.begin(), task.end());
  return all;
}

std::vector<double> TaskMeans(const TaskScores& scores) {
  std::vector<double> means;
  means.reserve(scores.size());
  for (const auto& task : scores) means.push_back(Mean(task));
  return means;
}

void Resample(std::span<const double> from, std::vector<double>& to, core::Rng& rng) {
  to.resize(from.size());
  for (double& v : to) v = from[rng.UniformInt(from.size())];
}

}  // namespace

double Mean(std::span<const double> x) {
  if (x.empty()) return kNaN;
  return std::accumulate(x.begin(), x.end(), 0.0) / static_cast<double>(x.size());
}

double StdDev(std::span<const double> x) {
  if (x.size() < 2) return kNaN;
  const double m = Mean(x);
  double ss = 0.0;
  for (double v : x) ss += (v - m) * (v - m);
  return std::sqrt(ss / static_cast<double>(x.size() - 1));
}

double Quantile(std::span<const double> x, double q) { return SortedQuantile(Sorted(x), q); }

double Median(std::span<const double> x) { return Quantile(x, 0.5); }

double TrimmedMean(std::span<const double> x, double proportion) {
  if (x.empty()) return kNaN;
  const std::vector<double> v = Sorted(x);
  const size_t cut = static_cast<size_t>(std::floor(proportion * static_cast<double>(v.size())));
  if (2 * cut >= v.size()) throw core::UsageError("trimmed mean: proportion too large");
  return Mean(std::span<const double>(v).subspan(cut, v.size() - 2 * cut));
}

double Iqm(std::span<const double> x) { return TrimmedMean(x, 0.25); }

double OptimalityGap(std::span<const double> x, double gamma) {
  if (x.empty()) return kNaN;
  double sum = 0.0;
  for (double v : x) sum += std::min(v, gamma);
  return gamma - sum / static_cast<double>(x.size());
}

double NormalizeScore(double score, double random, double reference) {
  return (score - random) / (reference - random);
}

std::string_view AggregateName(Aggregate aggregate) {
  switch (aggregate) {
    case Aggregate::kIqm:
      return "IQM";
    case Aggregate::kMedian:
      return "Median";
    case Aggregate::kMean:
      return "Mean";
    case Aggregate::kOptimalityGap:
      return "Optimality gap";
  }
  return "?";
}

double AggregateScores(const TaskScores& scores, Aggregate aggregate) {
  switch (aggregate) {
    case Aggregate::kIqm:
      return Iqm(Pooled(scores));
    case Aggregate::kMedian:
      return Median(TaskMeans(scores));
    case Aggregate::kMean:
      return Mean(TaskMeans(scores));
    case Aggregate::kOptimalityGap:
      return OptimalityGap(Pooled(scores));
  }
  return kNaN;
}

TaskScores StratifiedResample(const TaskScores& scores, core::Rng& rng) {
  TaskScores out(scores.size());
  for (size_t t = 0; t < scores.size(); ++t) Resample(scores[t], out[t], rng);
  return out;
}

Estimate PercentileInterval(double point, std::vector<double> replicates, double confidence) {
  std::sort(replicates.begin(), replicates.end());
  return {point, SortedQuantile(replicates, (1.0 - confidence) / 2.0),
          SortedQuantile(replicates, (1.0 + confidence) / 2.0)};
}

Estimate StratifiedBootstrap(const TaskScores& scores,
                             const std::function<double(const TaskScores&)>& statistic, int reps,
                             core::Rng& rng, double confidence) {
  std::vector<double> replicates;
  replicates.reserve(static_cast<size_t>(std::max(reps, 0)));
  TaskScores sample(scores.size());
  for (int r = 0; r < reps; ++r) {
    for (size_t t = 0; t < scores.size(); ++t) Resample(scores[t], sample[t], rng);
    replicates.push_back(statistic(sample));
  }
  return PercentileInterval(statistic(scores), std::move(replicates), confidence);
}

Estimate BootstrapAggregate(const TaskScores& scores, Aggregate aggregate, int reps, core::Rng& rng,
                            double confidence) {
  return StratifiedBootstrap(
      scores, [aggregate](const TaskScores& s) { return AggregateScores(s, aggregate); }, reps, rng,
      confidence);
}

double MannWhitneyProbability(std::span<const double> x, std::span<const double> y) {
  if (x.empty() || y.empty()) return kNaN;
  double u = 0.0;
  for (double a : x) {
    for (double b : y) u += a > b ? 1.0 : (a == b ? 0.5 : 0.0);
  }
  return u / (static_cast<double>(x.size()) * static_cast<double>(y.size()));
}

double ProbabilityOfImprovement(const TaskScores& x, const TaskScores& y) {
  if (x.size() != y.size()) throw core::UsageError("probability of improvement: task mismatch");
  std::vector<double> per_task;
  for (size_t t = 0; t < x.size(); ++t) per_task.push_back(MannWhitneyProbability(x[t], y[t]));
  return Mean(per_task);
}

Estimate BootstrapProbabilityOfImprovement(const TaskScores& x, const TaskScores& y, int reps,
                                           core::Rng& rng, double confidence) {
  const double point = ProbabilityOfImprovement(x, y);
  std::vector<double> replicates;
  TaskScores sx(x.size()), sy(y.size());
  for (int r = 0; r < reps; ++r) {
    for (size_t t = 0; t < x.size(); ++t) {
      Resample(x[t], sx[t], rng);
      Resample(y[t], sy[t], rng);
    }
    replicates.push_back(ProbabilityOfImprovement(sx, sy));
  }
  return PercentileInterval(point, std::move(replicates), confidence);
}

double ProfileFraction(const TaskScores& scores, double tau) {
  std::vector<double> per_task;
  for (const auto& task : scores) {
    if (task.empty()) continue;
    const auto above = std::count_if(task.begin(), task.end(), [tau](double v) { return v > tau; });
    per_task.push_back(static_cast<double>(above) / static_cast<double>(task.size()));
  }
  return Mean(per_task);
}

Profile PerformanceProfile(const TaskScores& scores, std::span<const double> taus, int reps,
                           core::Rng& rng, double confidence) {
  Profile p;
  p.tau.assign(taus.begin(), taus.end());
  std::vector<std::vector<double>> replicates(taus.size());
  TaskScores sample(scores.size());
  for (int r = 0; r < reps; ++r) {
    for (size_t t = 0; t < scores.size(); ++t) Resample(scores[t], sample[t], rng);
    for (size_t i = 0; i < taus.size(); ++i) {
      replicates[i].push_back(ProfileFraction(sample, taus[i]));
    }
  }
  for (size_t i = 0; i < taus.size(); ++i) {
    const Estimate e =
        PercentileInterval(ProfileFraction(scores, taus[i]), std::move(replicates[i]), confidence);
    p.fraction.push_back(e.point);
    p.lo.push_back(e.lo);
    p.hi.push_back(e.hi);
  }
  return p;
}

double RegularizedIncompleteBeta(double a, double b, double x) {
  if (!(a > 0.0) || !(b > 0.0)) return kNaN;
  if (x <= 0.0) return 0.0;
  if (x >= 1.0) return 1.0;
  // the continued fraction converges fast for x < (a + 1) / (a + b + 2); use symmetry otherwise
  if (x > (a + 1.0) / (a + b + 2.0)) return 1.0 - RegularizedIncompleteBeta(b, a, 1.0 - x);
  const double log_front =
      std::lgamma(a + b) - std::lgamma(a) - std::lgamma(b) + a * std::log(x) + b * std::log1p(-x);
  // modified Lentz evaluation of 1 / (1 + d1 / (1 + d2 / (1 + ...)))
  constexpr double kTiny = 1e-300;
  constexpr double kEps = 1e-16;
  double f = 1.0, c = 1.0, d = 0.0;
  for (int i = 0; i <= 2000; ++i) {
    double numerator;
    if (i == 0) {
      numerator = 1.0;
    } else {
      const int m = i / 2;
      if (i % 2 == 0) {
        numerator = m * (b - m) * x / ((a + 2.0 * m - 1.0) * (a + 2.0 * m));
      } else {
        numerator = -((a + m) * (a + b + m) * x) / ((a + 2.0 * m) * (a + 2.0 * m + 1.0));
      }
    }
    d = 1.0 + numerator * d;
    if (std::fabs(d) < kTiny) d = kTiny;
    d = 1.0 / d;
    c = 1.0 + numerator / c;
    if (std::fabs(c) < kTiny) c = kTiny;
    const double delta = c * d;
    f *= delta;
    if (std::fabs(1.0 - delta) < kEps) break;
  }
  // f = 1 / (1 + d1 / ...) times the leading 1 of the i == 0 step; divide out a
  return std::exp(log_front) * (f - 1.0) / a;
}

double StudentTCdf(double t, double df) {
  if (std::isnan(t) || !(df > 0.0)) return kNaN;
  if (std::isinf(t)) return t > 0 ? 1.0 : 0.0;
  const double tail = 0.5 * RegularizedIncompleteBeta(df / 2.0, 0.5, df / (df + t * t));
  return t > 0 ? 1.0 - tail : tail;
}

WelchResult WelchTTest(std::span<const double> x, std::span<const double> y) {
  if (x.size() < 2 || y.size() < 2) throw core::UsageError("Welch's t-test needs n >= 2 per side");
  const double nx = static_cast<double>(x.size()), ny = static_cast<double>(y.size());
  const double vx = StdDev(x) * StdDev(x) / nx, vy = StdDev(y) * StdDev(y) / ny;
  const double diff = Mean(x) - Mean(y);
  WelchResult r;
  if (vx + vy == 0.0) {
    r.t = kNaN;
    r.df = nx + ny - 2.0;
    r.p = diff == 0.0 ? 1.0 : 0.0;
    return r;
  }
  r.t = diff / std::sqrt(vx + vy);
  r.df = (vx + vy) * (vx + vy) / (vx * vx / (nx - 1.0) + vy * vy / (ny - 1.0));
  r.p = RegularizedIncompleteBeta(r.df / 2.0, 0.5, r.df / (r.df + r.t * r.t));
  return r;
}

Estimate BootstrapMeanDifference(std::span<const double> x, std::span<const double> y, int reps,
                                 core::Rng& rng, double confidence) {
  std::vector<double> replicates, sx, sy;
  for (int r = 0; r < reps; ++r) {
    Resample(x, sx, rng);
    Resample(y, sy, rng);
    replicates.push_back(Mean(sx) - Mean(sy));
  }
  return PercentileInterval(Mean(x) - Mean(y), std::move(replicates), confidence);
}

std::vector<double> LinearGrid(double lo, double hi, int n) {
  if (n <= 1 || lo == hi) return {lo};
  std::vector<double> grid(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) grid[i] = lo + (hi - lo) * i / (n - 1);
  grid.back() = hi;
  return grid;
}

std::vector<double> ResampleCurve(std::span<const double> x, std::span<const double> y,
                                  std::span<const double> grid) {
  if (x.size() != y.size()) throw core::UsageError("ResampleCurve: x and y differ in length");
  std::vector<double> out(grid.size(), kNaN);
  if (x.empty()) return out;
  for (size_t i = 0; i < grid.size(); ++i) {
    const double g = grid[i];
    if (g < x.front() || g > x.back()) continue;
    // j: the last index with x[j] <= g
    const size_t j = static_cast<size_t>(std::upper_bound(x.begin(), x.end(), g) - x.begin()) - 1;
    if (x[j] == g || j + 1 == x.size()) {
      out[i] = y[j];
    } else {
      const double w = (g - x[j]) / (x[j + 1] - x[j]);
      out[i] = y[j] + w * (y[j + 1] - y[j]);
    }
  }
  return out;
}

CurveBand BootstrapMeanCurve(const std::vector<std::vector<double>>& curves, int reps,
                             core::Rng& rng, double confidence) {
  CurveBand band;
  const size_t points = curves.empty() ? 0 : curves.front().size();
  const size_t runs = curves.size();
  // the mean over the runs of `pick` that have a value at point p
  auto mean_at = [&](const std::vector<size_t>& pick, size_t p) {
    double sum = 0.0;
    int n = 0;
    for (size_t r : pick) {
      const double v = curves[r][p];
      if (std::isnan(v)) continue;
      sum += v;
      ++n;
    }
    return n > 0 ? sum / n : kNaN;
  };
  std::vector<size_t> all(runs);
  std::iota(all.begin(), all.end(), 0);
  std::vector<std::vector<double>> replicates(points);
  std::vector<size_t> pick(runs);
  for (int r = 0; r < reps && runs > 0; ++r) {
    for (size_t& k : pick) k = rng.UniformInt(runs);
    for (size_t p = 0; p < points; ++p) {
      const double m = mean_at(pick, p);
      if (!std::isnan(m)) replicates[p].push_back(m);
    }
  }
  for (size_t p = 0; p < points; ++p) {
    int n = 0;
    for (size_t r = 0; r < runs; ++r) n += std::isnan(curves[r][p]) ? 0 : 1;
    const Estimate e = PercentileInterval(mean_at(all, p), std::move(replicates[p]), confidence);
    band.mean.push_back(e.point);
    band.lo.push_back(e.lo);
    band.hi.push_back(e.hi);
    band.n.push_back(n);
  }
  return band;
}

}  // namespace qwr::reports
