// Numbers as the report's tables show them and write them to CSV, one rule for every table.
#pragma once

#include <limits>
#include <string>

namespace qwr::reports {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A shown cell: compact (FormatNumber), "—" for NaN.
std::string CellNumber(double v);

// "mean ± sd" of shown cells; the mean alone when sd is NaN (one run).
std::string PlusMinus(double mean, double sd);

// A CSV field: ten significant digits, empty for NaN.
std::string CsvNumber(double v);

}  // namespace qwr::reports
