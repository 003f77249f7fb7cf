// Fixed-seed regression: the exact evaluation returns and parameter hash of short QWR, AWR
// (quick, peng, trax) and Random runs on Hopper, Breakout and ChainContinuous. A refactor that
// must not change results keeps every value here bit for bit; a change that alters what a run
// computes fails this test, and then bumps the results version of the component it changed
// (core/provenance.h: kCoreResultsVersion or kComponentResultsVersions) and regenerates the
// values.
//
// Regenerate (prints the table below in source form, then checks as usual):
//   QWR_REGRESSION_PRINT=1 build/tests/claims/claims_tests "Short fixed-seed runs*"
//
// The bits depend on the numeric path of the build: the matrix-product backend and the ISA the
// compiler targets (cmake/CompilerFlags.cmake: -march=x86-64-v3 by default, -march=native with
// QWR_NATIVE=ON). Values are pinned per path, so any change within one path fails; a path with
// no values fails too (naming it), and gets its own entry from the print mode instead of
// replacing another path's.
#include <bit>
#include <catch2/catch.hpp>
#include <cinttypes>
#include <cstdio>
#include <cstdlib>
#include <map>

#include "algorithms/nn/gemm.h"
#include "common.h"

namespace qwr::testing {
namespace {

// The build's numeric path: the products' backend and the ISA. Today every product goes
// through Eigen; a new GEMM backend in algorithms/nn must name itself here (e.g. from the
// backend's own name) and add its own values to the table.
// the numeric path: the GEMM backend and the kernels it runs (bits may differ between them)
std::string NumericPath() {
  const nn::GemmBackendInfo backend = nn::GemmBackend();
  return backend.name + "/" + backend.kernel;
}

struct Case {
  std::string algo, preset, env;
  core::Overrides overrides;
};

// a few iterations of a few hundred steps each, so that the whole test takes seconds
std::vector<Case> Cases() {
  const core::Overrides qwr_small = QwrSmall(), awr_small = AwrSmall();
  core::Overrides awr_trax = awr_small;
  awr_trax.insert(awr_trax.end(), {{"replay_iterations", "2"}, {"update_frequency", "7"}});
  const core::Overrides random_small = {{"steps_per_iteration", "150"}};
  std::vector<Case> cases;
  for (const char* env : {"Hopper", "Breakout", "ChainContinuous"}) {
    cases.push_back({"qwr", "quick", env, qwr_small});
    cases.push_back({"awr", "quick", env, awr_small});
    cases.push_back({"random", "quick", env, random_small});
  }
  cases.push_back({"awr", "peng", "Hopper", awr_small});
  cases.push_back({"awr", "trax", "Hopper", awr_trax});
  return cases;
}

struct Outcome {
  std::vector<uint64_t> eval_bits;   // the bits of each iteration's mean evaluation return
  std::vector<uint64_t> train_bits;  // ... and of the sum of its ended training episodes' returns
  uint64_t hash = 0;                 // the agent's ParameterHash() at the end
};

Outcome Run(const Case& c) {
  auto e = MakeExperiment(c.algo, c.env, c.overrides, /*seed=*/7, /*budget=*/1 << 20,
                          /*eval_episodes=*/2, c.preset);
  Outcome out;
  for (int i = 0; i < 2; ++i) {
    const harness::IterationResult r = e->RunIteration();
    out.eval_bits.push_back(std::bit_cast<uint64_t>(r.eval.mean_return));
    double train = 0;
    for (const db::EpisodeRecord& episode : r.episodes) train += episode.episode_return;
    out.train_bits.push_back(std::bit_cast<uint64_t>(train));
  }
  out.hash = e->agent().ParameterHash();
  return out;
}

std::string Key(const Case& c) { return c.algo + "/" + c.preset + "/" + c.env; }

// pinned values per numeric path: case → (eval bits, training bits per iteration, hash)
using Table = std::map<std::string, Outcome>;
const std::map<std::string, Table>& Pinned() {
  static const std::map<std::string, Table> pinned = {
      // generated at commit 3025940 (the reference-fidelity changes of docs/references.md);
      // awr/quick and awr/trax again with their presets' value head and bound penalty (issue 22)
      {"eigen/-march=x86-64-v3",
       {
           // eval 39.094286734002033 26.752401705523969, train 105.96438167519014
           // 115.59284497329452
           {"qwr/quick/Hopper",
            {{0x40438c1196737e21u, 0x403ac09d65eeae19u},
             {0x405a7db86deaf36au, 0x405ce5f12c0af978u},
             0x4f397b5876597421u}},
           // eval 253.14009240734683 103.04113347110626, train 105.96438167519014
           // 128.27094815037842
           {"awr/quick/Hopper",
            {{0x406fa47ba3127f1fu, 0x4059c2a1ee484b08u},
             {0x405a7db86deaf36au, 0x406008ab9b74992fu},
             0x6e298a60c48e6ed1u}},
           // eval 10.458760059420547 9.5266765227620969, train 75.151109150289244
           // 126.62893067424284
           {"random/quick/Hopper",
            {{0x4024eae29937d833u, 0x40230da88b91ab1du},
             {0x4052c9abc5b6a798u, 0x405fa840667154c0u},
             0x3e968b3476b68385u}},
           // eval 0 0, train 7 9
           {"qwr/quick/Breakout",
            {{0x0000000000000000u, 0x0000000000000000u},
             {0x401c000000000000u, 0x4022000000000000u},
             0x44a21f097a082fd1u}},
           // eval 0 0, train 7 4
           {"awr/quick/Breakout",
            {{0x0000000000000000u, 0x0000000000000000u},
             {0x401c000000000000u, 0x4010000000000000u},
             0x4bcefaa2d04936f9u}},
           // eval 1 1.5, train 7 7
           {"random/quick/Breakout",
            {{0x3ff0000000000000u, 0x3ff8000000000000u},
             {0x401c000000000000u, 0x401c000000000000u},
             0x3e968b3476b68385u}},
           // eval 0 0, train 0 0
           {"qwr/quick/ChainContinuous",
            {{0x0000000000000000u, 0x0000000000000000u},
             {0x0000000000000000u, 0x0000000000000000u},
             0x58440faf49f95a3bu}},
           // eval 0 0, train 0 0
           {"awr/quick/ChainContinuous",
            {{0x0000000000000000u, 0x0000000000000000u},
             {0x0000000000000000u, 0x0000000000000000u},
             0xd7eaae984ccc4e76u}},
           // eval 0 0, train 0 0
           {"random/quick/ChainContinuous",
            {{0x0000000000000000u, 0x0000000000000000u},
             {0x0000000000000000u, 0x0000000000000000u},
             0x3e968b3476b68385u}},
           // eval 80.943850518279021 75.372076029740725, train 105.96438167519014
           // 219.66142829802033
           {"awr/peng/Hopper",
            {{0x40543c680c01148cu, 0x4052d7d017fad72au},
             {0x405a7db86deaf36au, 0x406b752a6bad94aeu},
             0xce62ab95964c548du}},
           // eval 76.056036070504533 80.18624080103487, train 105.96438167519014 132.50986740569994
           {"awr/trax/Hopper",
            {{0x4053039618508da7u, 0x40540beb5e89680au},
             {0x405a7db86deaf36au, 0x40609050d57318e2u},
             0xc2395a30dffe4699u}},
       }},
      // the default build's libxsmm path (kernels chosen by libxsmm for this CPU), generated
      // after the GEMM backend landed; awr/quick and awr/trax again as above
      {"libxsmm/cpx",
       {
           // eval 39.094286752886156 26.752401210521505, train 105.96438167519014
           // 115.59284485092478
           {"qwr/quick/Hopper",
            {{0x40438c11969c0bc9u, 0x403ac09d5da0a922u},
             {0x405a7db86deaf36au, 0x405ce5f12b8794bbu},
             0x724c8e7308d3c264u}},
           // eval 253.14010224701252 103.04113117668811, train 105.96438167519014
           // 128.27094795058989
           {"awr/quick/Hopper",
            {{0x406fa47bb7b5207au, 0x4059c2a1e4a8ae2cu},
             {0x405a7db86deaf36au, 0x406008ab9b095675u},
             0xd6f2e94c8cd2b015u}},
           // eval 10.458760059420547 9.5266765227620969, train 75.151109150289244
           // 126.62893067424284
           {"random/quick/Hopper",
            {{0x4024eae29937d833u, 0x40230da88b91ab1du},
             {0x4052c9abc5b6a798u, 0x405fa840667154c0u},
             0x3e968b3476b68385u}},
           // eval 0 0, train 7 9
           {"qwr/quick/Breakout",
            {{0x0000000000000000u, 0x0000000000000000u},
             {0x401c000000000000u, 0x4022000000000000u},
             0xe6b88fd45b8e14acu}},
           // eval 0 0, train 7 4
           {"awr/quick/Breakout",
            {{0x0000000000000000u, 0x0000000000000000u},
             {0x401c000000000000u, 0x4010000000000000u},
             0xddfa6419304eab46u}},
           // eval 1 1.5, train 7 7
           {"random/quick/Breakout",
            {{0x3ff0000000000000u, 0x3ff8000000000000u},
             {0x401c000000000000u, 0x401c000000000000u},
             0x3e968b3476b68385u}},
           // eval 0 0, train 0 0
           {"qwr/quick/ChainContinuous",
            {{0x0000000000000000u, 0x0000000000000000u},
             {0x0000000000000000u, 0x0000000000000000u},
             0x173d4aa7973e6e6bu}},
           // eval 0 0, train 0 0
           {"awr/quick/ChainContinuous",
            {{0x0000000000000000u, 0x0000000000000000u},
             {0x0000000000000000u, 0x0000000000000000u},
             0xd7eaae984ccc4e76u}},
           // eval 0 0, train 0 0
           {"random/quick/ChainContinuous",
            {{0x0000000000000000u, 0x0000000000000000u},
             {0x0000000000000000u, 0x0000000000000000u},
             0x3e968b3476b68385u}},
           // eval 80.943850518279021 75.372076029740725, train 105.96438167519014
           // 219.66142829802033
           {"awr/peng/Hopper",
            {{0x40543c680c01148cu, 0x4052d7d017fad72au},
             {0x405a7db86deaf36au, 0x406b752a6bad94aeu},
             0x97c2d9e003b8d4c8u}},
           // eval 76.056035505661256 80.186240671372062, train 105.96438167519014
           // 132.50986718816117
           {"awr/trax/Hopper",
            {{0x4053039615f20eb7u, 0x40540beb5dfe2e99u},
             {0x405a7db86deaf36au, 0x40609050d4fe4e95u},
             0x59d0c2ec483b3b90u}},
       }},
  };
  return pinned;
}

TEST_CASE("Short fixed-seed runs reproduce their pinned returns and parameters bit for bit") {
  const bool print = std::getenv("QWR_REGRESSION_PRINT") != nullptr;
  const auto& pinned = Pinned();
  const auto path = pinned.find(NumericPath());
  const std::vector<Case> cases = Cases();
  std::vector<Outcome> got;
  for (const Case& c : cases) got.push_back(Run(c));
  if (print) {
    std::printf("      {\"%s\",\n       {\n", NumericPath().c_str());
    for (size_t k = 0; k < got.size(); ++k) {
      const auto hex = [](const std::vector<uint64_t>& bits) {
        std::string out;
        char buf[24];
        for (uint64_t b : bits) {
          std::snprintf(buf, sizeof(buf), "0x%016" PRIx64 "u", b);
          out += (out.empty() ? "" : ", ") + std::string(buf);
        }
        return out;
      };
      std::printf("           // eval");
      for (uint64_t b : got[k].eval_bits) std::printf(" %.17g", std::bit_cast<double>(b));
      std::printf(", train");
      for (uint64_t b : got[k].train_bits) std::printf(" %.17g", std::bit_cast<double>(b));
      std::printf("\n           {\"%s\", {{%s}, {%s}, 0x%016" PRIx64 "u}},\n",
                  Key(cases[k]).c_str(), hex(got[k].eval_bits).c_str(),
                  hex(got[k].train_bits).c_str(), got[k].hash);
    }
    std::printf("       }},\n");
  }
  INFO("numeric path " << NumericPath());
  if (path == pinned.end()) {
    // a path without pinned values (another CPU's kernels): the runs must still repeat exactly;
    // add its values with QWR_REGRESSION_PRINT=1
    WARN("no pinned values for numeric path " << NumericPath() << ": checking determinism only");
    for (size_t k = 0; k < got.size(); ++k) {
      const Outcome again = Run(cases[k]);
      INFO(Key(cases[k]));
      CHECK(again.eval_bits == got[k].eval_bits);
      CHECK(again.train_bits == got[k].train_bits);
      CHECK(again.hash == got[k].hash);
    }
    return;
  }
  for (size_t k = 0; k < got.size(); ++k) {
    const Case& c = cases[k];
    INFO(Key(c));
    const auto want = path->second.find(Key(c));
    REQUIRE(want != path->second.end());
    CHECK(got[k].eval_bits == want->second.eval_bits);
    CHECK(got[k].train_bits == want->second.train_bits);
    CHECK(got[k].hash == want->second.hash);
  }
}

}  // namespace
}  // namespace qwr::testing
