// Store, the CSV export: one file per table, and every stored number of every run as one long
// tidy file.
#include <fmt/format.h>

#include <filesystem>
#include <string>
#include <system_error>

#include "core/serialize.h"
#include "core/strings.h"
#include "db/schema.h"
#include "db/statement.h"
#include "db/store.h"

namespace qwr::db {

void Store::ExportCsv(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) Fail(fmt::format("cannot create the export folder {}: {}", dir, ec.message()));
  for (const TableInfo& t : kTables) {
    if (t.since > schema_) continue;
    Statement s = Query(fmt::format("SELECT * FROM {} ORDER BY {}", t.name, t.order_by));
    std::string csv;
    const int n = s.Columns();
    for (int c = 0; c < n; ++c) {
      if (c > 0) csv += ',';
      csv += core::CsvField(s.ColumnName(c));
    }
    csv += "\r\n";
    while (s.Step()) {
      for (int c = 0; c < n; ++c) {
        if (c > 0) csv += ',';
        if (s.IsNull(c)) continue;
        // reals in their shortest form that reads back to the same double
        if (s.IsReal(c)) {
          csv += fmt::format("{}", s.Real(c));
        } else {
          csv += core::CsvField(s.Text(c));
        }
      }
      csv += "\r\n";
    }
    core::WriteFileAtomic((std::filesystem::path(dir) / (std::string(t.name) + ".csv")).string(),
                          csv);
  }
}

std::string Store::LongCsv() {
  // k orders the metrics of one env step: the evaluation, the statistics, the episode
  Statement s = Query(
      "SELECT r.run_id, r.label, r.env, r.seed, m.env_steps, m.metric, m.value FROM runs r JOIN ("
      "SELECT run_id, env_steps, 'eval_return' AS metric, mean_return AS value, 0 AS k FROM evals "
      "UNION ALL SELECT run_id, env_steps, 'eval_return_std', std_return, 1 FROM evals "
      "UNION ALL SELECT run_id, env_steps, key, value, 2 FROM iteration_stats "
      "UNION ALL SELECT run_id, env_steps, 'episode_return', return, 3 FROM episodes "
      "UNION ALL SELECT run_id, env_steps, 'episode_length', length, 4 FROM episodes"
      ") m ON m.run_id = r.run_id "
      "ORDER BY r.label, r.env, r.seed, r.run_id, m.env_steps, m.k, m.metric");
  std::string csv =
      core::CsvLine({"run_id", "label", "env", "seed", "env_steps", "metric", "value"});
  while (s.Step()) {
    // reals in their shortest form that reads back to the same double
    std::string value;
    if (s.IsReal(6)) {
      value = fmt::format("{}", s.Real(6));
    } else if (!s.IsNull(6)) {
      value = std::to_string(s.Int(6));
    }
    csv += core::CsvField(s.Text(0)) + ',' + core::CsvField(s.Text(1)) + ',' +
           core::CsvField(s.Text(2)) + ',' + std::to_string(static_cast<uint64_t>(s.Int(3))) + ',' +
           std::to_string(s.Int(4)) + ',' + core::CsvField(s.Text(5)) + ',' + value + '\n';
  }
  return csv;
}

}  // namespace qwr::db
