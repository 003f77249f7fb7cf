// The checkpoint file (harness/checkpoint.h): its envelope round trips, today's format is read
// as it is written, and a damaged file is refused naming the file.
#include "harness/checkpoint.h"

#include <catch2/catch.hpp>
#include <filesystem>
#include <memory>
#include <string>

#include "algorithms/nn/gemm.h"
#include "algorithms/registry.h"
#include "core/error.h"
#include "core/hash.h"
#include "core/provenance.h"
#include "core/serialize.h"
#include "harness/experiment.h"
#include "tests/temp_dir.h"

namespace qwr::harness {
namespace {

using qwr::testing::TempDir;

constexpr const char* kRunId = "0123456789abcdef";

std::unique_ptr<Experiment> Fresh() {
  const algorithms::AlgoConfig config = algorithms::Resolve("qwr", "quick", "ChainGrid", "toy", {});
  return BuildExperiment(config, /*seed=*/7, /*budget=*/1000, /*eval_episodes=*/1);
}

// the experiment's exact state
std::string StateOf(const Experiment& experiment) {
  core::Writer out;
  experiment.Save(out);
  return out.bytes();
}

core::ResultsVersions Versions() { return core::CurrentResultsVersions("qwr", "toy"); }

// a staged iteration with every field set
db::IterationRecord StagedRecord() {
  db::IterationRecord r;
  r.iteration = 3;
  r.env_steps = 300;
  r.wall_seconds = 1.5;
  r.cpu_seconds = 1.25;
  r.eval = db::EvalSummary{-2.5, 0.75, 4, 1.5};
  r.stats = {{"critic_loss", 0.125}, {"actor_loss", -3.0}};
  r.episodes = {{0, 100, 4.5, 100}, {1, 250, -1.0, 150}};
  r.checkpoint_path = "/tmp/x.ckpt";
  return r;
}

TEST_CASE("A checkpoint round trips the experiment, the run's totals and the staged iterations",
          "[harness][checkpoint]") {
  TempDir dir;
  const std::string path = dir / "run.ckpt";
  auto experiment = Fresh();
  experiment->RunIteration();
  CheckpointTotals totals;
  totals.wall_seconds = 12.5;
  totals.cpu_seconds = 11.75;
  totals.staged.replace_at = 5000;
  totals.staged.records = {StagedRecord()};
  WriteCheckpoint(path, kRunId, Versions(), *experiment, totals);

  auto restored = Fresh();
  REQUIRE(StateOf(*restored) != StateOf(*experiment));
  const CheckpointTotals read = ReadCheckpoint(path, kRunId, Versions(), *restored);
  CHECK(StateOf(*restored) == StateOf(*experiment));
  CHECK(restored->iteration() == 1);
  CHECK(read.wall_seconds == 12.5);
  CHECK(read.cpu_seconds == 11.75);
  CHECK(read.staged.replace_at == 5000);
  REQUIRE(read.staged.records.size() == 1);
  const db::IterationRecord& r = read.staged.records[0];
  const db::IterationRecord want = StagedRecord();
  CHECK(r.iteration == want.iteration);
  CHECK(r.env_steps == want.env_steps);
  CHECK(r.wall_seconds == want.wall_seconds);
  CHECK(r.cpu_seconds == want.cpu_seconds);
  REQUIRE(r.eval.has_value());
  CHECK(r.eval->mean_return == -2.5);
  CHECK(r.eval->std_return == 0.75);
  CHECK(r.eval->episodes == 4);
  REQUIRE(r.stats.size() == 2);
  CHECK(r.stats[1].key == "actor_loss");
  CHECK(r.stats[1].value == -3.0);
  REQUIRE(r.episodes.size() == 2);
  CHECK(r.episodes[1].env_steps == 250);
  CHECK(r.episodes[1].episode_return == -1.0);
  CHECK(r.episodes[1].length == 150);
  CHECK(r.checkpoint_path == want.checkpoint_path);

  // the staged section alone, and an iteration without an evaluation
  Staged no_eval;
  no_eval.replace_at = 1;
  no_eval.records = {StagedRecord()};
  no_eval.records[0].eval.reset();
  core::Writer out;
  WriteStaged(out, no_eval);
  core::Reader in(out.bytes(), "staged");
  const Staged back = ReadStaged(in);
  CHECK(in.AtEnd());
  REQUIRE(back.records.size() == 1);
  CHECK_FALSE(back.records[0].eval.has_value());
}

// A checkpoint spelled out byte by byte: magic, format, checksum of the payload, the payload (run
// id, code version, results versions, wall and CPU seconds, GEMM backend, staged iterations,
// from format 6 the stored rows it belongs with, the state).
std::string CheckpointBytes(uint64_t format, const std::string& state, std::string* payload_out) {
  core::Writer payload;
  payload.Str(kRunId);
  payload.Str(core::VersionString());
  payload.Str(Versions().Text());
  payload.F64(3.5);
  payload.F64(2.5);
  payload.Str(nn::GemmBackendString());
  payload.Str("staged");
  payload.I64(0);
  payload.U64(0);
  if (format >= 6) {
    payload.Str("rows");
    payload.I64(1);
    payload.U64(0x0123456789abcdefULL);
  }
  payload.Raw(state.data(), state.size());
  core::Writer file;
  file.Str("qwr-checkpoint");
  file.U64(format);
  file.U64(core::Hash64(payload.bytes()));
  file.Str(payload.bytes());
  if (payload_out != nullptr) *payload_out = payload.bytes();
  return file.bytes();
}

TEST_CASE("Today's checkpoint format is read and written byte for byte as format 6",
          "[harness][checkpoint]") {
  TempDir dir;
  auto experiment = Fresh();
  experiment->RunIteration();
  const std::string state = StateOf(*experiment);
  std::string payload;
  const std::string bytes = CheckpointBytes(6, state, &payload);

  const std::string by_hand = dir / "by_hand.ckpt";
  core::WriteFileAtomic(by_hand, bytes);
  auto restored = Fresh();
  const CheckpointTotals totals = ReadCheckpoint(by_hand, kRunId, Versions(), *restored);
  CHECK(StateOf(*restored) == state);
  CHECK(totals.wall_seconds == 3.5);
  CHECK(totals.cpu_seconds == 2.5);
  CHECK(totals.staged.replace_at == 0);
  CHECK(totals.staged.records.empty());
  CHECK(totals.stored_iterations == std::optional<int64_t>(1));
  CHECK(totals.rows_digest == 0x0123456789abcdefULL);

  const std::string written = dir / "written.ckpt";
  WriteCheckpoint(written, kRunId, Versions(), *experiment, totals);
  CHECK(core::ReadFile(written) == bytes);
  uint64_t format = 0;
  CHECK(CheckpointPayload(bytes, written, &format) == payload);
  CHECK(format == kCheckpointFormat);
  CHECK(kCheckpointFormat == 6);
}

TEST_CASE("A format-5 checkpoint (the campaign's in flight) is read, without stored rows",
          "[harness][checkpoint][issue26]") {
  TempDir dir;
  auto experiment = Fresh();
  experiment->RunIteration();
  const std::string state = StateOf(*experiment);
  const std::string path = dir / "five.ckpt";
  core::WriteFileAtomic(path, CheckpointBytes(5, state, nullptr));
  auto restored = Fresh();
  const CheckpointTotals totals = ReadCheckpoint(path, kRunId, Versions(), *restored);
  CHECK(StateOf(*restored) == state);
  CHECK(totals.wall_seconds == 3.5);
  CHECK_FALSE(totals.stored_iterations.has_value());
  uint64_t format = 0;
  CheckpointPayload(core::ReadFile(path), path, &format);
  CHECK(format == 5);
}

TEST_CASE("A truncated, corrupted or foreign checkpoint is refused with a message naming the file",
          "[harness][checkpoint]") {
  TempDir dir;
  const std::string path = dir / "run.ckpt";
  auto experiment = Fresh();
  experiment->RunIteration();
  WriteCheckpoint(path, kRunId, Versions(), *experiment, CheckpointTotals{});
  const std::string bytes = core::ReadFile(path);
  auto refused = [&](const std::string& contents, const std::string& run_id) -> std::string {
    core::WriteFileAtomic(path, contents);
    auto target = Fresh();
    try {
      ReadCheckpoint(path, run_id, Versions(), *target);
    } catch (const core::RuntimeError& e) {
      return e.what();
    }
    return "";
  };
  SECTION("truncated") {
    for (const size_t keep : {size_t{0}, size_t{10}, bytes.size() / 2, bytes.size() - 1}) {
      INFO("kept " << keep << " of " << bytes.size() << " bytes");
      const std::string message = refused(bytes.substr(0, keep), kRunId);
      CHECK_THAT(message, Catch::Contains(path));
    }
  }
  SECTION("one flipped bit in the payload") {
    std::string damaged = bytes;
    damaged[damaged.size() - 17] ^= 0x04;
    const std::string message = refused(damaged, kRunId);
    CHECK_THAT(message, Catch::Contains(path));
    CHECK_THAT(message, Catch::Contains("checksum mismatch"));
  }
  SECTION("not a checkpoint") {
    const std::string message = refused("SQLite format 3", kRunId);
    CHECK_THAT(message, Catch::Contains(path + " is not a qwr checkpoint"));
  }
  SECTION("another run's") {
    const std::string message = refused(bytes, "fedcba9876543210");
    CHECK_THAT(message, Catch::Contains(path));
    CHECK_THAT(message, Catch::Contains("checkpoint of run 0123456789abcdef, not of run "
                                        "fedcba9876543210"));
  }
  SECTION("a format this build does not read") {
    core::Reader in(bytes, path);
    in.Tag(kCheckpointMagic);
    in.U64();
    const std::string rest = bytes.substr(bytes.size() - in.Remaining());
    core::Writer other;
    other.Tag(kCheckpointMagic);
    other.U64(7);
    other.Raw(rest.data(), rest.size());
    const std::string message = refused(other.bytes(), kRunId);
    CHECK_THAT(message, Catch::Contains(path));
    CHECK_THAT(message, Catch::Contains("checkpoint format 7 is not this build's format 6"));
  }
}

}  // namespace
}  // namespace qwr::harness
