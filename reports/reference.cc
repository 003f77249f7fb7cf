#include "reports/reference.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/data.h"
#include "core/error.h"

namespace qwr::reports {
namespace {

bool EqualsIgnoreCase(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    if (std::tolower(static_cast<unsigned char>(a[i])) !=
        std::tolower(static_cast<unsigned char>(b[i]))) {
      return false;
    }
  }
  return true;
}

// comma-separated fields; the reference file has no quoted fields, so none are accepted
std::vector<std::string> SplitFields(const std::string& line) {
  std::vector<std::string> fields;
  std::string field;
  std::istringstream ss(line);
  while (std::getline(ss, field, ',')) fields.push_back(field);
  if (!line.empty() && line.back() == ',') fields.push_back("");
  return fields;
}

double ParseDouble(const std::string& s, std::string_view name, int line_no) {
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (s.empty() || end != s.c_str() + s.size()) {
    throw core::RuntimeError(fmt::format("{}:{}: '{}' is not a number", name, line_no, s));
  }
  return v;
}

}  // namespace

std::string DefaultReferencePath() { return core::FindData("reference-results.csv"); }

std::vector<ReferenceRow> ParseReference(std::string_view text, std::string_view name) {
  static const std::vector<std::string> kHeader = {"source",    "suite", "env",    "algorithm",
                                                   "env_steps", "value", "spread", "spread_kind",
                                                   "runs",      "note"};
  std::istringstream in{std::string(text)};
  std::string line;
  int line_no = 0;
  std::vector<ReferenceRow> rows;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    std::vector<std::string> f = SplitFields(line);
    if (line_no == 1) {
      if (f != kHeader) {
        throw core::RuntimeError(fmt::format("{}:1: unexpected header '{}'", name, line));
      }
      continue;
    }
    if (f.size() != kHeader.size()) {
      throw core::RuntimeError(fmt::format("{}:{}: expected {} fields, found {}", name, line_no,
                                           kHeader.size(), f.size()));
    }
    ReferenceRow row;
    row.source = f[0];
    row.suite = f[1];
    row.env = f[2];
    row.algorithm = f[3];
    row.env_steps = static_cast<int64_t>(ParseDouble(f[4], name, line_no));
    row.value = ParseDouble(f[5], name, line_no);
    if (!f[6].empty()) row.spread = ParseDouble(f[6], name, line_no);
    row.spread_kind = f[7];
    if (!f[8].empty()) row.runs = static_cast<int>(ParseDouble(f[8], name, line_no));
    row.note = f[9];
    rows.push_back(std::move(row));
  }
  if (line_no == 0) throw core::RuntimeError(fmt::format("{}: empty reference file", name));
  return rows;
}

void ApplyReferenceChecks(std::vector<ReferenceRow>& rows, std::string_view text,
                          std::string_view name) {
  std::istringstream in{std::string(text)};
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    const std::vector<std::string> f = SplitFields(line);
    if (line_no == 1) {
      if (f != std::vector<std::string>{"source", "env", "algorithm", "table", "check"}) {
        throw core::RuntimeError(fmt::format("{}:1: unexpected header '{}'", name, line));
      }
      continue;
    }
    if (f.size() != 5) {
      throw core::RuntimeError(
          fmt::format("{}:{}: expected 5 fields, found {}", name, line_no, f.size()));
    }
    if (f[4] != "verified" && f[4] != "unverified" && f[4].rfind("suspect: ", 0) != 0) {
      throw core::RuntimeError(
          fmt::format("{}:{}: check must be verified, unverified or 'suspect: <why>', found '{}'",
                      name, line_no, f[4]));
    }
    // later lines override earlier ones; `*` matches every env or algorithm
    for (ReferenceRow& row : rows) {
      if (row.source == f[0] && (f[1] == "*" || row.env == f[1]) &&
          (f[2] == "*" || row.algorithm == f[2])) {
        row.table = f[3];
        row.check = f[4];
      }
    }
  }
}

std::vector<ReferenceRow> LoadReference(const std::string& path) {
  auto read = [](const std::string& p, std::string& text) {
    std::ifstream in(p, std::ios::binary);
    if (!in) return false;
    std::stringstream ss;
    ss << in.rdbuf();
    text = ss.str();
    return true;
  };
  std::string text;
  if (!read(path, text)) {
    throw core::RuntimeError(fmt::format("cannot read reference results '{}'", path));
  }
  std::vector<ReferenceRow> rows = ParseReference(text, path);
  const std::string checks =
      (std::filesystem::path(path).parent_path() / "reference-checks.csv").string();
  if (read(checks, text)) ApplyReferenceChecks(rows, text, checks);
  return rows;
}

const ReferenceRow* FindReference(const std::vector<ReferenceRow>& rows, std::string_view suite,
                                  std::string_view env, std::string_view algorithm,
                                  int64_t env_steps) {
  const ReferenceRow* best = nullptr;
  for (const ReferenceRow& row : rows) {
    if (!EqualsIgnoreCase(row.suite, suite) || !EqualsIgnoreCase(row.env, env) ||
        !EqualsIgnoreCase(row.algorithm, algorithm)) {
      continue;
    }
    if (best == nullptr ||
        std::llabs(row.env_steps - env_steps) < std::llabs(best->env_steps - env_steps)) {
      best = &row;
    }
  }
  return best;
}

std::optional<double> BestReference(const std::vector<ReferenceRow>& rows, std::string_view source,
                                    std::string_view suite, std::string_view env,
                                    int64_t env_steps) {
  std::optional<double> best;
  for (const ReferenceRow& row : rows) {
    // a suspect value (e.g. a transcription error) stays out of normalisation until confirmed
    if (row.Suspect() || row.source != source || !EqualsIgnoreCase(row.suite, suite) ||
        !EqualsIgnoreCase(row.env, env) || row.env_steps != env_steps) {
      continue;
    }
    if (!best || row.value > *best) best = row.value;
  }
  return best;
}

}  // namespace qwr::reports
