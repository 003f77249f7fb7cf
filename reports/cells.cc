#include "reports/cells.h"

#include <fmt/format.h>

#include <cmath>

#include "reports/svg.h"

namespace qwr::reports {

std::string CellNumber(double v) { return std::isnan(v) ? "—" : FormatNumber(v); }

std::string PlusMinus(double mean, double sd) {
  if (std::isnan(sd)) return CellNumber(mean);
  return CellNumber(mean) + " ± " + CellNumber(sd);
}

std::string CsvNumber(double v) {
  return std::isnan(v) ? std::string() : fmt::format("{:.10g}", v);
}

}  // namespace qwr::reports
