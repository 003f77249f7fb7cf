// A helper for slurm_integration.sh: writes the Slurm folder of a sweep (with the fake resolver
// of the unit tests) and reads cells back from its manifest, so that the shell test exercises
// the real generator and manifest reader.
//   sweeps_slurm_fixture write SWEEP.toml DIR QWR_BINARY DB
//   sweeps_slurm_fixture cell MANIFEST INDEX      prints "run_id<TAB>label<TAB>env<TAB>seed"
//   sweeps_slurm_fixture list MANIFEST            prints every run id, one a line
#include <cstdio>
#include <exception>
#include <string>

#include "sweeps/slurm.h"
#include "test_util.h"

int main(int argc, char** argv) {
  using namespace qwr::sweeps;
  const std::string command = argc > 1 ? argv[1] : "";
  try {
    if (command == "write" && argc == 6) {
      SlurmOptions options;
      options.qwr_binary = argv[4];
      options.db = argv[5];
      options.max_parallel = 2;
      options.time = "00:05:00";
      options.merge_time = "00:05:00";
      options.mem = "";
      WriteSlurm(MakePlan(ParseSpecFile(argv[2]), testing::FakeResolve), argv[3], options);
      return 0;
    }
    if (command == "cell" && argc == 4) {
      const Cell c = ReadManifestCell(argv[2], std::stoi(argv[3]));
      std::printf("%s\t%s\t%s\t%llu\n", c.run_id.c_str(), c.label.c_str(), c.env.c_str(),
                  static_cast<unsigned long long>(c.seed));
      return 0;
    }
    if (command == "list" && argc == 3) {
      for (const Cell& c : ReadManifest(argv[2]).cells) std::printf("%s\n", c.run_id.c_str());
      return 0;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sweeps_slurm_fixture: %s\n", e.what());
    return 1;
  }
  std::fprintf(stderr,
               "usage: sweeps_slurm_fixture write SWEEP DIR QWR DB | cell MANIFEST I | "
               "list MANIFEST\n");
  return 2;
}
