// A run's checkpoint file: the envelope (magic, format, checksum of the payload) around the run
// it belongs to, the versions that wrote it, the run's totals, the iterations a restart holds
// back and the whole experiment state. Written atomically after every iteration; read back
// bit for bit, so that a resumed run computes what an uninterrupted one does.
#ifndef QWR_HARNESS_CHECKPOINT_H_
#define QWR_HARNESS_CHECKPOINT_H_

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/provenance.h"
#include "core/serialize.h"
#include "db/store.h"
#include "harness/experiment.h"

namespace qwr::harness {

inline constexpr std::string_view kCheckpointMagic = "qwr-checkpoint";
// 2: the results version follows the code version
// 3: the GEMM backend follows the run's wall and CPU seconds
// 4: the payload is length-prefixed and carries a checksum; it holds the GEMM backend and the
//    iterations a restart has trained but not yet stored (formats 2 and 3 are still read)
// 5: the run's results versions per component (core::ResultsVersions::Text) instead of the one
//    results version (format 4 is still read: its number stands for every component)
// 6: the database rows the checkpoint belongs with: how many iterations the run's database held
//    when it was written and their db::Store::RowsDigest (formats 5 and 4 are still read: they
//    carry neither, and are matched to the database by their iteration count alone)
inline constexpr uint64_t kCheckpointFormat = 6;

// What runs were computed with before the GEMM backend was recorded (format-2 checkpoints,
// provenance without gemm_backend=): every build before the backend existed.
inline constexpr std::string_view kLegacyGemmBackend = "eigen 3.4.0 -march=x86-64-v3 threads=1";

// Iterations a restart has trained while the rows of the attempt it replaces stay stored; they
// replace those rows once the restart reaches `replace_at` env steps. Not staging: replace_at 0.
struct Staged {
  int64_t replace_at = 0;
  std::vector<db::IterationRecord> records;
};

// The staged iterations as a checkpoint holds them (tag "staged").
void WriteStaged(core::Writer& out, const Staged& staged);
Staged ReadStaged(core::Reader& in);

// The run's totals a checkpoint carries besides the experiment state.
struct CheckpointTotals {
  double wall_seconds = 0, cpu_seconds = 0;
  Staged staged;
  // the stored rows the checkpoint was written after: the iterations the run's database held
  // (a staging restart's: those of the attempt it replaces) and their db::Store::RowsDigest;
  // unset in a checkpoint before format 6
  std::optional<int64_t> stored_iterations;
  uint64_t rows_digest = db::kEmptyRowsDigest;
};

// Writes the checkpoint of `run_id` atomically (core::WriteFileAtomic) in today's format.
void WriteCheckpoint(const std::string& path, const std::string& run_id,
                     const core::ResultsVersions& versions, const Experiment& experiment,
                     const CheckpointTotals& totals);

// Loads a checkpoint (today's format, 5, 4, or the unchecksummed 3 and 2) into `experiment` and
// returns its totals; core::RuntimeError naming `path` if it is damaged or belongs to another
// run, results versions or GEMM backend.
CheckpointTotals ReadCheckpoint(const std::string& path, const std::string& run_id,
                                const core::ResultsVersions& current, Experiment& experiment);

// Checks a checkpoint's envelope (magic, format, checksum of the payload) and returns the
// payload (and, if `format` is given, stores the format there: 4, 5 or 6); core::RuntimeError
// naming `source` otherwise. Exposed for the fuzz target.
std::string CheckpointPayload(std::string_view bytes, const std::string& source,
                              uint64_t* format = nullptr);

}  // namespace qwr::harness

#endif  // QWR_HARNESS_CHECKPOINT_H_
