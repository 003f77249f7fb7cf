#include "core/clock.h"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <sstream>

#include "core/error.h"

namespace qwr::core {

double WallClock() {
  if (const char* file = std::getenv("QWR_CLOCK_FILE"); file != nullptr && *file != '\0') {
    std::ifstream in(file);
    double now = 0;
    if (!(in >> now) || !std::isfinite(now)) {
      throw RuntimeError(fmt::format(
          "QWR_CLOCK_FILE={}: cannot read a unix time from it (the file must hold one number)",
          file));
    }
    return now;
  }
  using std::chrono::duration;
  using std::chrono::system_clock;
  return duration<double>(system_clock::now().time_since_epoch()).count();
}

double ProcessCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}

double ParseDuration(const std::string& flag, const std::string& text) {
  auto bad = [&]() -> UsageError {
    return UsageError(fmt::format(
        "{} '{}' is not a duration; give a positive number of seconds or a sum of parts with "
        "units d, h, m, s (e.g. 90, 45m, 2h, 1h30m, 1.5h)",
        flag, text));
  };
  if (text.empty()) throw bad();
  double total = 0;
  size_t pos = 0;
  while (pos < text.size()) {
    size_t used = 0;
    double value = 0;
    try {
      value = std::stod(text.substr(pos), &used);
    } catch (const std::exception&) {
      throw bad();
    }
    // stod accepts "inf", "nan", hex and a sign: only plain decimals are durations
    for (size_t k = pos; k < pos + used; ++k) {
      if (!(std::isdigit(static_cast<unsigned char>(text[k])) || text[k] == '.')) throw bad();
    }
    pos += used;
    double unit = 1;
    if (pos < text.size()) {
      switch (text[pos]) {
        case 'd':
          unit = 86400;
          break;
        case 'h':
          unit = 3600;
          break;
        case 'm':
          unit = 60;
          break;
        case 's':
          unit = 1;
          break;
        default:
          throw bad();
      }
      ++pos;
    } else if (total > 0) {
      throw bad();  // "1h30": a bare number only as the whole text
    }
    total += value * unit;
  }
  if (!(total > 0) || !std::isfinite(total)) throw bad();
  return total;
}

std::string FormatDuration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  // beyond what a long holds in seconds (lround is undefined there): whole hours
  if (seconds >= 1e15) return fmt::format("{:.0f}h", seconds / 3600);
  const long s = std::lround(seconds);
  if (s >= 3600) return fmt::format("{}h{:02}m", s / 3600, (s % 3600) / 60);
  if (s >= 60) return fmt::format("{}m{:02}s", s / 60, s % 60);
  return fmt::format("{}s", s);
}

std::string FormatLocalTime(std::time_t t, const char* format) {
  std::tm tm{};
  localtime_r(&t, &tm);
  char buf[64];
  return std::string(buf, std::strftime(buf, sizeof(buf), format, &tm));
}

}  // namespace qwr::core
