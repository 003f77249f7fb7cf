// libFuzzer target: `--set key=value` text → core::ParseAssignment → the QWR and AWR settings
// resolver (every ParamSpec parser). Bad input must end in core::UsageError.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "algorithms/registry.h"
#include "core/error.h"
#include "core/params.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const auto assignment = qwr::core::ParseAssignment(text);
    for (const char* algo : {"qwr", "awr"}) {
      try {
        qwr::algorithms::Resolve(algo, "quick", "ChainGrid", "toy", {assignment});
      } catch (const qwr::core::UsageError&) {
      }
    }
  } catch (const qwr::core::UsageError&) {
  }
  return 0;
}
