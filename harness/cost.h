// The cost model of a cell: how long, in wall seconds on this machine, the iterations a run
// has left will take. One model serves `qwr sweep --deadline` (which cell fits), the campaign's
// status (core-hours left, expected finish) and its start lines.
#ifndef QWR_HARNESS_COST_H_
#define QWR_HARNESS_COST_H_

#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace qwr::harness {

// Wall seconds per iteration, and where the figure comes from.
struct CostEstimate {
  double seconds_per_iteration = 0;
  std::string source;  // "measured: last 20 iterations on host vm" or "default for qwr paper"
};

// Seconds per iteration a cell of this algorithm and preset is assumed to take when nothing was
// measured on this machine yet: the paper presets' figures on the 2-core development machine
// beside one busy core (docs/results.md), kDefaultSecondsPerIteration for everything else.
inline constexpr double kDefaultSecondsPerIteration = 60;
double DefaultSecondsPerIteration(const std::string& algo, const std::string& preset);

// The env steps an iteration of these resolved settings collects: steps_per_iteration from the
// settings text, 1000 when it has none.
int64_t StepsPerIteration(const std::string& settings);

// The iterations a run of these resolved settings takes for `budget` env steps.
int64_t IterationsFor(const std::string& settings, int64_t budget);

class CostModel {
 public:
  // How many of the most recent iteration times a measurement averages.
  static constexpr int kRecentIterations = 20;

  // Reads the wall time between consecutive stored iterations of every run in the databases
  // whose provenance names `host` (absent databases are skipped; each is opened read-only).
  static CostModel FromDatabases(const std::vector<std::string>& paths, const std::string& host);

  // Adds one measured iteration (`recorded` orders them: the most recent count).
  void Add(const std::string& label, const std::string& env, double recorded, double seconds);

  // The mean of the most recent measured iterations of this label and env, else the default.
  CostEstimate PerIteration(const std::string& label, const std::string& env,
                            const std::string& algo, const std::string& preset) const;

 private:
  std::map<std::pair<std::string, std::string>, std::vector<std::pair<double, double>>> samples_;
  std::string host_;
};

}  // namespace qwr::harness

#endif  // QWR_HARNESS_COST_H_
