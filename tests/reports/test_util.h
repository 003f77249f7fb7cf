// Helpers shared by the report tests: reading the written files and fresh output folders.
#ifndef QWR_TESTS_REPORTS_TEST_UTIL_H_
#define QWR_TESTS_REPORTS_TEST_UTIL_H_

#include <catch2/catch.hpp>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "envs/toy/chain.h"
#include "reports/report_data.h"

namespace qwr::reports::test_util {

// A done run of `algo` under `label`, trained to 100K steps: evaluations at 0, 50K (`half`) and
// 100K (`final`) steps, `wall` seconds of wall and CPU time.
inline ReportRun MakeRun(const std::string& env, const std::string& suite, const std::string& algo,
                         const std::string& label, uint64_t seed, double half, double final,
                         double wall) {
  ReportRun r;
  r.run_id = env + "-" + label + "-" + std::to_string(seed);
  r.algo = algo;
  r.label = label;
  r.preset = "paper";
  r.env = env;
  r.suite = suite;
  r.seed = seed;
  r.status = "done";
  r.settings = "algo = " + algo + "\n";
  r.provenance = {{"code_version", "abc123"}};
  r.wall_seconds = wall;
  r.cpu_seconds = wall;
  r.budget = 100000;
  r.evals = {{0, 0.0, 0.0, 0.0}, {50000, half, 1.0, wall / 2}, {100000, final, 1.0, wall}};
  return r;
}

// The exact uniform-policy returns of the two chains, as `qwr report` passes them.
inline std::map<std::string, double> ChainUniformReturns() {
  return {{"ChainContinuous", envs::ChainContinuous::UniformReturn()},
          {"ChainGrid", envs::ChainGrid::UniformReturn()}};
}

// Theorem 2 numbers in the shape `qwr report` passes them (algorithms/qwr/theorem2.h computes
// the real ones; tests/algorithms/qwr/theorem2_test.cc checks those): a KL that falls over 2
// actor steps on a chain of 20 states.
inline Theorem2Numbers SomeTheorem2() {
  Theorem2Numbers t;
  t.gamma = 0.9;
  t.beta = 0.1;
  t.mu_right = 0.5;
  t.actor_lr = 1e-2;
  t.actor_steps = 2;
  t.kl = {0.5, 0.05, 0.001};
  for (int k = 0; k < 20; ++k) t.pi_star_right.push_back(0.5 + 0.025 * k);
  return t;
}

inline std::string ReadAll(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// a CSV file as rows of fields, the header first (quoted fields supported)
inline std::vector<std::vector<std::string>> ReadCsvRows(const std::filesystem::path& p) {
  const std::string text = ReadAll(p);
  std::vector<std::vector<std::string>> rows(1);
  std::string field;
  bool quoted = false;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (quoted) {
      if (c == '"' && i + 1 < text.size() && text[i + 1] == '"') {
        field += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        field += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      rows.back().push_back(field);
      field.clear();
    } else if (c == '\n') {
      rows.back().push_back(field);
      field.clear();
      rows.emplace_back();
    } else {
      field += c;
    }
  }
  if (rows.back().empty()) rows.pop_back();
  return rows;
}

// a CSV file as rows of column → value
inline std::vector<std::map<std::string, std::string>> ReadCsv(const std::filesystem::path& p) {
  const std::vector<std::vector<std::string>> rows = ReadCsvRows(p);
  std::vector<std::map<std::string, std::string>> out;
  for (size_t r = 1; r < rows.size(); ++r) {
    std::map<std::string, std::string> m;
    for (size_t c = 0; c < rows[0].size() && c < rows[r].size(); ++c) m[rows[0][c]] = rows[r][c];
    out.push_back(m);
  }
  return out;
}

inline std::map<std::string, std::string> FindRow(
    const std::vector<std::map<std::string, std::string>>& rows,
    const std::map<std::string, std::string>& match) {
  for (const auto& row : rows) {
    bool ok = true;
    for (const auto& [k, v] : match) ok = ok && row.count(k) && row.at(k) == v;
    if (ok) return row;
  }
  FAIL("no row matches");
  return {};
}

inline double D(const std::map<std::string, std::string>& row, const std::string& key) {
  REQUIRE(row.count(key));
  return std::stod(row.at(key));
}

inline std::filesystem::path TempDir(const std::string& name) {
  const std::filesystem::path p = std::filesystem::path(QWR_BINARY_DIR) / "test_reports" / name;
  std::filesystem::remove_all(p);
  return p;
}

}  // namespace qwr::reports::test_util

#endif  // QWR_TESTS_REPORTS_TEST_UTIL_H_
