// The wall clock that deadlines are measured on: unix seconds, from the system clock, or, when
// QWR_CLOCK_FILE names a file, the number written in it (so that a test moves time forward by
// writing the file, and a deadline is tested without sleeping).
#ifndef QWR_CORE_CLOCK_H_
#define QWR_CORE_CLOCK_H_

#include <ctime>
#include <string>

namespace qwr::core {

// Unix seconds now. With QWR_CLOCK_FILE set, the file's number; RuntimeError naming the file when
// it cannot be read or holds no number.
double WallClock();

// CPU seconds this process has used (CLOCK_PROCESS_CPUTIME_ID).
double ProcessCpuSeconds();

// Seconds of a duration text: "90", "90s", "45m", "2h", "1h30m", "1.5h", "1d"; UsageError naming
// `flag` and the valid forms otherwise (also for zero, negative or non-finite durations).
double ParseDuration(const std::string& flag, const std::string& text);

// A duration as people read it: "1h02m", "3m05s", "12s"; "?" when it is negative or not finite.
std::string FormatDuration(double seconds);

// `t` in local time by a strftime format, e.g. "%Y-%m-%d %H:%M:%S".
std::string FormatLocalTime(std::time_t t, const char* format);

}  // namespace qwr::core

#endif  // QWR_CORE_CLOCK_H_
