#include "core/params.h"

#include <fmt/format.h>

#include <charconv>
#include <cmath>

namespace qwr::core {
namespace {

std::string Trim(std::string_view s) {
  size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return std::string(s.substr(b, e - b));
}

}  // namespace

std::pair<std::string, std::string> ParseAssignment(std::string_view text) {
  const size_t eq = text.find('=');
  if (eq == std::string_view::npos) {
    throw UsageError("malformed assignment '" + std::string(text) + "': expected key=value");
  }
  std::string key = Trim(text.substr(0, eq));
  if (key.empty()) {
    throw UsageError("malformed assignment '" + std::string(text) + "': empty key");
  }
  return {std::move(key), Trim(text.substr(eq + 1))};
}

int ParseIntValue(std::string_view key, std::string_view text, int lo, int hi) {
  const std::string t = Trim(text);
  long long v = 0;
  const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
  if (t.empty() || ec != std::errc() || ptr != t.data() + t.size()) {
    throw UsageError(
        fmt::format("parameter '{}' expects an integer in [{}, {}], got '{}'", key, lo, hi, text));
  }
  if (v < lo || v > hi) {
    throw UsageError(fmt::format("parameter '{}' = {} is out of range [{}, {}]", key, v, lo, hi));
  }
  return static_cast<int>(v);
}

double ParseDoubleValue(std::string_view key, std::string_view text, double lo, double hi) {
  const std::string t = Trim(text);
  double v = 0;
  const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
  if (t.empty() || ec != std::errc() || ptr != t.data() + t.size() || !std::isfinite(v)) {
    throw UsageError(fmt::format("parameter '{}' expects a number in [{}, {}], got '{}'", key,
                                 FormatDouble(lo), FormatDouble(hi), text));
  }
  if (v < lo || v > hi) {
    throw UsageError(fmt::format("parameter '{}' = {} is out of range [{}, {}]", key, t,
                                 FormatDouble(lo), FormatDouble(hi)));
  }
  return v;
}

bool ParseBoolValue(std::string_view key, std::string_view text) {
  const std::string t = Trim(text);
  if (t == "true" || t == "1" || t == "on") return true;
  if (t == "false" || t == "0" || t == "off") return false;
  throw UsageError(
      fmt::format("parameter '{}' expects true|false, got '{}'", key, std::string(text)));
}

std::vector<int> ParseIntListValue(std::string_view key, std::string_view text, int lo, int hi) {
  std::vector<int> out;
  const std::string t = Trim(text);
  size_t start = 0;
  while (start <= t.size()) {
    const size_t comma = t.find(',', start);
    const size_t end = comma == std::string::npos ? t.size() : comma;
    out.push_back(ParseIntValue(key, std::string_view(t).substr(start, end - start), lo, hi));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

std::string FormatDouble(double v) { return fmt::format("{}", v); }

}  // namespace qwr::core
