#include "core/count.h"

#include <cctype>
#include <charconv>
#include <cmath>
#include <string>

#include "core/error.h"

namespace qwr::core {

int64_t ParseCount(std::string_view what, std::string_view text, int64_t lo, int64_t hi) {
  const std::string range = "[" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  auto bad = [&] {
    return UsageError(std::string(what) + " expects an integer in " + range +
                      " (e.g. 100000, 100_000, 1e5, 100k), got '" + std::string(text) + "'");
  };
  auto out_of_range = [&] {
    return UsageError(std::string(what) + " " + std::string(text) + " is out of range " + range);
  };
  // the suffix, then the digits with their separators removed
  std::string_view body = text;
  double scale = 1;
  if (!body.empty()) {
    const char last = body.back();
    if (last == 'k' || last == 'M' || last == 'G') {
      scale = last == 'k' ? 1e3 : last == 'M' ? 1e6 : 1e9;
      body.remove_suffix(1);
    }
  }
  std::string number;
  for (size_t i = 0; i < body.size(); ++i) {
    if (body[i] != '_') {
      number += body[i];
      continue;
    }
    const bool between_digits = i > 0 && i + 1 < body.size() &&
                                std::isdigit(static_cast<unsigned char>(body[i - 1])) &&
                                std::isdigit(static_cast<unsigned char>(body[i + 1]));
    if (!between_digits) throw bad();
  }
  if (number.empty()) throw bad();
  const char* begin = number.data();
  const char* end = number.data() + number.size();
  // plain digits exactly, beyond 2^53 too
  if (scale == 1 && number.find_first_of(".eE") == std::string::npos) {
    int64_t v = 0;
    const auto [ptr, ec] = std::from_chars(begin, end, v);
    if (ec == std::errc::result_out_of_range && ptr == end) throw out_of_range();
    if (ec != std::errc() || ptr != end) throw bad();
    if (v < lo || v > hi) throw out_of_range();
    return v;
  }
  // a decimal or scientific number: only digits, one point, an exponent (no inf, nan, hex)
  for (const char c : number) {
    if (!std::isdigit(static_cast<unsigned char>(c)) && c != '.' && c != 'e' && c != 'E' &&
        c != '-' && c != '+') {
      throw bad();
    }
  }
  double v = 0;
  const auto [ptr, ec] = std::from_chars(begin, end, v, std::chars_format::general);
  if (ec == std::errc::result_out_of_range && ptr == end) throw out_of_range();
  if (ec != std::errc() || ptr != end || !std::isfinite(v)) throw bad();
  v *= scale;
  if (v != std::floor(v)) throw bad();
  // 2^63 and beyond are not int64 values
  if (v >= 9223372036854775808.0 || v < -9223372036854775808.0) throw out_of_range();
  const auto n = static_cast<int64_t>(v);
  if (n < lo || n > hi) throw out_of_range();
  return n;
}

}  // namespace qwr::core
