// Small string helpers: edit distance and "did you mean" suggestions.
#ifndef QWR_CORE_STRINGS_H_
#define QWR_CORE_STRINGS_H_

#include <string>
#include <string_view>
#include <vector>

namespace qwr::core {

// Levenshtein distance (case-insensitive).
int EditDistance(std::string_view a, std::string_view b);

// The candidate closest to `name` by edit distance (first on ties); empty if none.
std::string Nearest(std::string_view name, const std::vector<std::string>& candidates);

// "unknown <what> 'name' (did you mean 'x'?); valid: a, b, c" as a UsageError.
[[noreturn]] void ThrowUnknown(std::string_view what, std::string_view name,
                               const std::vector<std::string>& valid);

// `text` with every control character (below 0x20, and 0x7f) written as \xHH, and every C1
// control (U+0080 to U+009F) and bidirectional control (U+061C, U+200E, U+200F, U+202A to
// U+202E, U+2066 to U+2069) as \uHHHH, so that printing it cannot move the cursor, recolour or
// retitle a terminal, nor reorder the text shown after it.
std::string TerminalSafe(std::string_view text);

// `text` as a CSV cell a spreadsheet shows as text: one that starts with = + - @, tab or CR and is
// not a number gets a leading apostrophe (the OWASP advice against formula injection).
std::string CsvSafe(std::string_view text);

// One CSV field: CsvSafe, then quoted per RFC 4180 when it holds a comma, quote, CR or LF.
std::string CsvField(std::string_view raw);

// The fields as one CSV line (CsvField each), ended by "\n".
std::string CsvLine(const std::vector<std::string>& fields);

// ASCII letters in lower case (suite, env and algorithm names compared without case).
std::string Lowercase(std::string_view text);

// Comma-joined list.
std::string Join(const std::vector<std::string>& items, std::string_view sep = ", ");

}  // namespace qwr::core

#endif  // QWR_CORE_STRINGS_H_
