// The one rule for run labels (the CLI's --label and a sweep entry's label alike).
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace qwr::core {

// What is wrong with a run label, or "" when nothing is: a label names a run in tables, file
// names and reports, so it has at most kMaxLabelLength bytes, no control characters, and no
// whitespace at either end (nor only whitespace).
inline constexpr size_t kMaxLabelLength = 100;
std::string LabelProblem(std::string_view label);

}  // namespace qwr::core
