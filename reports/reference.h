// Published reference results, loaded at run time from reports/reference-results.csv.
//
// The CSV began as a copy of the project spec's reference-results.csv: the QWR paper's
// Table 1 (MuJoCo, 100K env steps, mean ± std over 5 runs) and Table 2 (Atari ALE, 100K), and
// CleanRL's SAC at 1M steps for scale; the `source` and `note` columns name each row's origin,
// and reference-checks.csv beside it (kept apart so that binaries built before it still parse
// the file) states per row the version and table each value comes from (`table`) and whether it
// was checked against the paper's text (`verified`; none could be from here: `unverified`) or
// looks like a transcription error (`suspect: <why>`).
// Rows match on suite AND env, so MinAtar results are never set beside the paper's Atari rows.
#ifndef QWR_REPORTS_REFERENCE_H_
#define QWR_REPORTS_REFERENCE_H_

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace qwr::reports {

// One published value.
struct ReferenceRow {
  std::string source;     // e.g. "qwr_paper_table1"
  std::string suite;      // "mujoco", "atari"
  std::string env;        // e.g. "Hopper"
  std::string algorithm;  // e.g. "QWR-LSE", "AWR"
  int64_t env_steps = 0;
  double value = 0.0;
  std::optional<double> spread;  // e.g. the ± of the paper's table
  std::string spread_kind;       // "plus_minus" or "none"
  std::optional<int> runs;       // number of runs behind the value, if stated
  std::string note;
  std::string table;  // the version and table the value comes from (reference-checks.csv)
  // "verified" (checked against the paper's text), "unverified" (not checkable from here), or
  // "suspect: <why>" (looks like a transcription error)
  std::string check = "unverified";
  bool Suspect() const { return check.rfind("suspect", 0) == 0; }
};

// reference-results.csv in the data folder (core/data.h: $QWR_DATA_DIR, else share/qwr beside
// the binary, where the build and `cmake --install` put it); RuntimeError naming where it looked.
std::string DefaultReferencePath();

// Parses the reference CSV and applies reference-checks.csv from the same folder when it exists;
// throws core::RuntimeError naming the file and line on bad input.
std::vector<ReferenceRow> LoadReference(const std::string& path);

// Applies the text of a reference-checks.csv (header source,env,algorithm,table,check; `*`
// matches any env or algorithm; later lines win) to `rows`.
void ApplyReferenceChecks(std::vector<ReferenceRow>& rows, std::string_view text,
                          std::string_view name);

// Parses reference CSV text (`name` is used in error messages).
std::vector<ReferenceRow> ParseReference(std::string_view text, std::string_view name);

// The row for (suite, env, algorithm) — compared case-insensitively — preferring one at exactly
// `env_steps`, else the one with the nearest env_steps; nullptr if suite, env and algorithm
// match no row.
const ReferenceRow* FindReference(const std::vector<ReferenceRow>& rows, std::string_view suite,
                                  std::string_view env, std::string_view algorithm,
                                  int64_t env_steps);

// The best (largest) value of the source `source` for (suite, env) at `env_steps`, if any;
// suspect rows are skipped.
std::optional<double> BestReference(const std::vector<ReferenceRow>& rows, std::string_view source,
                                    std::string_view suite, std::string_view env,
                                    int64_t env_steps);

}  // namespace qwr::reports

#endif  // QWR_REPORTS_REFERENCE_H_
