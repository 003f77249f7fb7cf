// libFuzzer target: sweep file text → sweeps::ParseSpec. Bad input must end in core::UsageError;
// anything else (a crash, a sanitizer report, another exception) is a finding.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "core/error.h"
#include "sweeps/plan.h"
#include "sweeps/spec.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const qwr::sweeps::Spec spec = qwr::sweeps::ParseSpec(text, "fuzz.toml");
    // a parsed spec is counted without expanding it
    (void)qwr::sweeps::CountCells(spec);
  } catch (const qwr::core::UsageError&) {
  }
  return 0;
}
