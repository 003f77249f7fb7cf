// libFuzzer target: the checkpoint reader. Two layers:
//   - the whole input as a checkpoint file: harness::CheckpointPayload (magic, format,
//     checksum);
//   - a valid experiment state (QWR quick on ChainGrid) damaged as the input says, loaded by
//     Experiment::Load: the checksum would refuse nearly every damaged file before the loader,
//     so the loader is fuzzed directly. Input: 8 bytes of offset, 1 byte of mode (overwrite,
//     truncate, insert), then the bytes to write.
// Damaged input must end in core::RuntimeError.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>
#include <string>

#include "algorithms/registry.h"
#include "core/error.h"
#include "core/serialize.h"
#include "harness/experiment.h"
#include "harness/run.h"

namespace {

std::unique_ptr<qwr::harness::Experiment> Fresh() {
  const qwr::algorithms::AlgoConfig config =
      qwr::algorithms::Resolve("qwr", "quick", "ChainGrid", "toy", {});
  return qwr::harness::BuildExperiment(config, /*seed=*/1, /*budget=*/1000, /*eval_episodes=*/1);
}

const std::string& ValidState() {
  static const std::string state = [] {
    qwr::core::Writer out;
    Fresh()->Save(out);
    return out.Take();
  }();
  return state;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  try {
    qwr::harness::CheckpointPayload(input, "fuzz.ckpt");
  } catch (const qwr::core::RuntimeError&) {
  }
  if (size < 9) return 0;
  uint64_t offset = 0;
  std::memcpy(&offset, data, 8);
  const int mode = data[8] % 3;
  const std::string_view patch = input.substr(9);
  std::string state = ValidState();
  offset %= state.size();
  if (mode == 0) {
    state.replace(offset, std::min(patch.size(), state.size() - offset), patch);
  } else if (mode == 1) {
    state.resize(offset);
  } else {
    state.insert(offset, patch);
  }
  static std::unique_ptr<qwr::harness::Experiment> experiment = Fresh();
  try {
    qwr::core::Reader in(state, "fuzz state");
    experiment->Load(in);
  } catch (const qwr::core::RuntimeError&) {
    experiment = Fresh();  // a failed load may leave it half-loaded
  }
  return 0;
}
