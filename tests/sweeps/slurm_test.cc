#include "sweeps/slurm.h"

#include <sys/stat.h>

#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>

#include "core/error.h"
#include "test_util.h"

namespace qwr::sweeps {
namespace {

namespace fs = std::filesystem;
using testing::Lines;
using testing::Slurp;
using testing::Spit;
using testing::TempDir;

Plan TwelveCells() {
  return MakePlan(ParseSpec("name = \"t\"\nenvs = [\"A\", \"B\"]\nseeds = 3\nbudget = 10\n"
                            "[[entry]]\nlabel = \"x\"\nalgo = \"a\"\n"
                            "[[entry]]\nlabel = \"y\"\nalgo = \"b\"\n",
                            "t.toml"),
                  testing::FakeResolve);
}

bool HasLine(const std::string& text, const std::string& line) {
  for (const std::string& l : Lines(text)) {
    if (l == line) return true;
  }
  return false;
}

// runs a shell command line, returning its exit code
int Shell(const std::string& command) {
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// a fake qwr recording its arguments, one per line, into $QWR_FAKE_ARGS
void WriteFakeQwr(const std::string& path, const std::string& body) {
  Spit(path, "#!/bin/bash\nprintf '%s\\n' \"$@\" > \"$QWR_FAKE_ARGS\"\n" + body);
  ::chmod(path.c_str(), 0755);
}

TEST_CASE("The array script declares the array, logs, warning signal, requeue and resources") {
  TempDir dir("slurm");
  SlurmOptions options;
  options.qwr_binary = "/opt/qwr/bin/qwr";
  options.db = dir / "results.sqlite";
  options.max_parallel = 3;
  options.time = "02:00:00";
  options.cpus_per_task = 2;
  options.mem = "3G";
  options.partition = "short";
  WriteSlurm(TwelveCells(), dir / "out", options);
  const std::string out = dir / "out";
  const std::string array = Slurp(out + "/array.sbatch");
  CHECK(Lines(array)[0] == "#!/bin/bash");
  CHECK(HasLine(array, "#SBATCH --array=0-11%3"));
  CHECK(HasLine(array, "#SBATCH --output=" + out + "/logs/%A_%a.out"));
  CHECK(HasLine(array, "#SBATCH --signal=B:USR1@120"));
  CHECK(HasLine(array, "#SBATCH --requeue"));
  CHECK(HasLine(array, "#SBATCH --time=02:00:00"));
  CHECK(HasLine(array, "#SBATCH --cpus-per-task=2"));
  CHECK(HasLine(array, "#SBATCH --mem=3G"));
  CHECK(HasLine(array, "#SBATCH --partition=short"));
  CHECK(HasLine(array, "#SBATCH --job-name=qwr-t"));
  CHECK(HasLine(array, "qwr='/opt/qwr/bin/qwr'"));
  CHECK_THAT(array, Catch::Contains("\"$qwr\" task --manifest \"$dir/manifest\" --index "
                                    "\"$task\" --db \"$dir/shards/$task.sqlite\""));
  CHECK(fs::is_directory(out + "/logs"));
  CHECK(fs::is_directory(out + "/shards"));
  CHECK(ReadManifest(out + "/manifest").cells.size() == 12);

  const std::string merge = Slurp(out + "/merge.sbatch");
  CHECK(HasLine(merge, "#SBATCH --job-name=qwr-t-merge"));
  CHECK(HasLine(merge, "db='" + (dir / "results.sqlite") + "'"));
  CHECK_THAT(merge, Catch::Contains("exec \"$qwr\" db merge \"${shards[@]}\" --into \"$db\""));

  const std::string submit = Slurp(out + "/submit.sh");
  CHECK_THAT(submit, Catch::Contains("sbatch --parsable \"$dir/array.sbatch\""));
  CHECK_THAT(submit, Catch::Contains("--dependency=afterok:\"$array\""));
  for (const char* script : {"array.sbatch", "merge.sbatch", "submit.sh"}) {
    INFO(script);
    CHECK((fs::status(out + "/" + script).permissions() & fs::perms::owner_exec) !=
          fs::perms::none);
    CHECK(Shell("bash -n '" + out + "/" + script + "'") == 0);
  }
}

TEST_CASE("Without a parallel limit or partition those lines are left out") {
  TempDir dir("slurm_plain");
  SlurmOptions options;
  options.qwr_binary = "qwr";
  options.db = dir / "db.sqlite";
  WriteSlurm(TwelveCells(), dir.str(), options);
  const std::string array = Slurp(dir / "array.sbatch");
  CHECK(HasLine(array, "#SBATCH --array=0-11"));
  CHECK_THAT(array, !Catch::Contains("--partition"));
}

TEST_CASE("An array task runs its manifest cell into its own shard and requeues on exit 75") {
  TempDir dir("slurm_task");
  SlurmOptions options;
  options.qwr_binary = dir / "fake-qwr";
  options.db = dir / "db.sqlite";
  WriteSlurm(TwelveCells(), dir / "s", options);
  const std::string s = dir / "s";
  // scontrol stands in on PATH and records what it is asked
  fs::create_directories(dir / "bin");
  Spit(dir / "bin/scontrol", "#!/bin/sh\necho \"$@\" > \"$QWR_FAKE_SCONTROL\"\n");
  ::chmod((dir / "bin/scontrol").c_str(), 0755);
  const std::string env = "QWR_FAKE_ARGS='" + (dir / "args") + "' QWR_FAKE_SCONTROL='" +
                          (dir / "scontrol") + "' PATH='" + (dir / "bin") +
                          "':\"$PATH\" SLURM_ARRAY_TASK_ID=7 SLURM_JOB_ID=1234 ";

  WriteFakeQwr(dir / "fake-qwr", "exit 0\n");
  CHECK(Shell(env + "bash '" + s + "/array.sbatch' > /dev/null") == 0);
  const std::vector<std::string> expected = {"task", "--manifest", s + "/manifest",       "--index",
                                             "7",    "--db",       s + "/shards/7.sqlite"};
  CHECK(Lines(Slurp(dir / "args")) == expected);
  CHECK_FALSE(fs::exists(dir / "scontrol"));

  WriteFakeQwr(dir / "fake-qwr", "exit 75\n");
  CHECK(Shell(env + "bash '" + s + "/array.sbatch' > /dev/null") == 75);
  CHECK(Slurp(dir / "scontrol") == "requeue 1234\n");
}

TEST_CASE("The array task forwards Slurm's USR1 warning to qwr and returns its exit code") {
  TempDir dir("slurm_usr1");
  SlurmOptions options;
  options.qwr_binary = dir / "fake-qwr";
  options.db = dir / "db.sqlite";
  WriteSlurm(TwelveCells(), dir / "s", options);
  fs::create_directories(dir / "bin");
  Spit(dir / "bin/scontrol", "#!/bin/sh\necho \"$@\" > \"$QWR_FAKE_SCONTROL\"\n");
  ::chmod((dir / "bin/scontrol").c_str(), 0755);
  // the fake qwr says when it is ready, then checkpoints (a short pause) on USR1 and exits 75
  WriteFakeQwr(dir / "fake-qwr",
               "trap 'kill $s; sleep 0.2; echo usr1 > \"$QWR_FAKE_USR1\"; exit 75' USR1\n"
               "sleep 10 & s=$!\ntouch \"$QWR_FAKE_READY\"\nwait $s\nexit 0\n");
  const std::string script =
      "export QWR_FAKE_ARGS='" + (dir / "args") + "' QWR_FAKE_SCONTROL='" + (dir / "scontrol") +
      "' QWR_FAKE_USR1='" + (dir / "usr1") + "' QWR_FAKE_READY='" + (dir / "ready") + "' PATH='" +
      (dir / "bin") + "':\"$PATH\" SLURM_ARRAY_TASK_ID=0 SLURM_JOB_ID=99\n" + "bash '" +
      (dir / "s/array.sbatch") + "' > /dev/null & b=$!\n" +
      "for i in $(seq 100); do [ -e \"$QWR_FAKE_READY\" ] && break; sleep 0.05; done\n" +
      "kill -USR1 $b\nwait $b\n";
  Spit(dir / "run.sh", script);
  CHECK(Shell("bash '" + (dir / "run.sh") + "'") == 75);
  CHECK(Slurp(dir / "usr1") == "usr1\n");
  CHECK(Slurp(dir / "scontrol") == "requeue 99\n");
}

TEST_CASE("The merge job merges every shard into the database and refuses missing shards") {
  TempDir dir("slurm_merge");
  SlurmOptions options;
  options.qwr_binary = dir / "fake-qwr";
  options.db = dir / "out/db.sqlite";
  const Plan plan = TwelveCells();
  WriteSlurm(plan, dir / "s", options);
  WriteFakeQwr(dir / "fake-qwr", "exit 0\n");
  const std::string env = "QWR_FAKE_ARGS='" + (dir / "args") + "' ";
  const std::string merge = "bash '" + (dir / "s/merge.sbatch") + "' > /dev/null 2>&1";

  for (int i = 0; i < 11; ++i) Spit(dir / ("s/shards/" + std::to_string(i) + ".sqlite"), "");
  CHECK(Shell(env + merge) == 1);  // one shard short
  Spit(dir / "s/shards/11.sqlite", "");
  CHECK(Shell(env + merge) == 0);
  const std::vector<std::string> args = Lines(Slurp(dir / "args"));
  REQUIRE(args.size() == 2 + 12 + 2);
  CHECK(args[0] == "db");
  CHECK(args[1] == "merge");
  CHECK(args[2] == dir / "s/shards/0.sqlite");
  CHECK(args[14] == "--into");
  CHECK(args[15] == dir / "out/db.sqlite");
  CHECK(fs::is_directory(dir / "out"));
}

TEST_CASE("Paths that cannot go into #SBATCH lines and empty plans are usage errors") {
  TempDir dir("slurm_bad");
  SlurmOptions options;
  options.qwr_binary = "qwr";
  options.db = "db.sqlite";
  CHECK_THROWS_AS(WriteSlurm(TwelveCells(), dir / "with space", options), core::UsageError);
  CHECK_THROWS_AS(WriteSlurm(Plan{}, dir / "empty", options), core::UsageError);
  options.time = "1 day";
  CHECK_THROWS_AS(WriteSlurm(TwelveCells(), dir / "t", options), core::UsageError);
}

}  // namespace
}  // namespace qwr::sweeps
