// `qwr verify`: retrains a stored run's first iterations from scratch, in memory, and compares
// what it computes with what the database holds, bit for bit. This is how a reader checks a
// number of a committed database without rerunning the whole budget, and how a change proves
// that it left stored results alone.
#ifndef QWR_HARNESS_VERIFY_H_
#define QWR_HARNESS_VERIFY_H_

#include <cstdint>
#include <optional>
#include <string>

namespace qwr::harness {

struct VerifyOptions {
  std::string db_path = "results.sqlite";
  std::string run;                    // a run id or a unique prefix of one
  std::optional<int64_t> iterations;  // unset: every stored iteration
  bool quiet = false;                 // no per-iteration lines on stderr
};

struct VerifyResult {
  std::string run_id;
  int64_t iterations_checked = 0;  // iterations retrained and compared
  int64_t iterations_stored = 0;
  int64_t evaluations = 0, statistics = 0, episodes = 0, parameter_hashes = 0;
  // empty when everything compared equal; else the first difference, e.g.
  // "iteration 2: statistic critic_loss stored 0.5 (0x3fe0000000000000), recomputed ..."
  std::string difference;
  double cpu_seconds = 0;
  bool ok() const { return difference.empty(); }
};

// The run's id for `text`: the id itself or the one run whose id starts with it; UsageError
// naming the database when none or several match.
std::string FindRunId(const std::string& db_path, const std::string& text);

// Retrains and compares: the env steps of every iteration, its evaluation (mean, std, episode
// count), every stored statistic except time/* (among them the parameter hash, where the run
// stored one), and its training episodes (index, env steps, return, length). Throws UsageError,
// comparing nothing, when the run was computed under another results version or GEMM backend
// (name, version, kernels, threads) than this binary's, or has no stored iterations.
VerifyResult VerifyRun(const VerifyOptions& options);

// One line saying what was checked, or the first difference.
std::string DescribeVerify(const VerifyResult& result);

}  // namespace qwr::harness

#endif  // QWR_HARNESS_VERIFY_H_
