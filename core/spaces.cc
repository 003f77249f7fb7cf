#include "core/spaces.h"

#include <fmt/format.h>

#include <algorithm>

#include "core/params.h"

namespace qwr::core {

std::string ActionSpace::ToString() const {
  if (discrete()) return fmt::format("Discrete({})", n);
  const bool uniform =
      std::all_of(low.begin(), low.end(), [&](double v) { return v == low[0]; }) &&
      std::all_of(high.begin(), high.end(), [&](double v) { return v == high[0]; });
  if (uniform && !low.empty()) {
    return fmt::format("Box({}, [{}, {}])", low.size(), FormatDouble(low[0]),
                       FormatDouble(high[0]));
  }
  return fmt::format("Box({})", low.size());
}

}  // namespace qwr::core
