// Counts written as people write them: "100000", "100_000", "1e5", "100k" (the integer flags of
// the CLI: --steps, --eval-episodes, --jobs, ...).
#ifndef QWR_CORE_COUNT_H_
#define QWR_CORE_COUNT_H_

#include <cstdint>
#include <string_view>

namespace qwr::core {

// The integer a count is written as, in [lo, hi]: digits with single `_` between them
// ("100_000"), a decimal or scientific number that is an integer ("1e5", "2.5e4"), and either
// with a suffix k (10^3), M (10^6) or G (10^9) ("100k", "1.5M"). UsageError naming `what`, the
// forms and the range otherwise ("out of range" for an integer outside [lo, hi]).
int64_t ParseCount(std::string_view what, std::string_view text, int64_t lo, int64_t hi);

}  // namespace qwr::core

#endif  // QWR_CORE_COUNT_H_
