#include "sweeps/spec.h"

#include <catch2/catch.hpp>

#include "core/error.h"
#include "test_util.h"

namespace qwr::sweeps {
namespace {

// the UsageError message of parsing `text`, or "" when it parses
std::string ErrorOf(const std::string& text) {
  try {
    ParseSpec(text, "t.toml");
  } catch (const core::UsageError& e) {
    return e.what();
  }
  return "";
}

const char* kHead =
    "name = \"s\"\n"           // line 1
    "envs = [\"A\", \"B\"]\n"  // line 2
    "seeds = 3\n"              // line 3
    "budget = 1000\n";         // line 4

TEST_CASE("A sweep file parses into entries with sweep-level envs, seeds and budget") {
  const Spec spec = ParseSpec(std::string(kHead) +
                                  "[[entry]]\n"
                                  "label = \"QWR-LSE\"\n"
                                  "algo = \"qwr\"\n"
                                  "preset = \"quick\"\n"
                                  "[entry.overrides]\n"
                                  "aggregate = \"lse\"\n"
                                  "temperature = 0.5\n"
                                  "n_samples = 8\n"
                                  "normalize = true\n"
                                  "hidden = [256, 128]\n"
                                  "[[entry]]\n"
                                  "label = \"Random\"\n"
                                  "algo = \"random\"\n"
                                  "seeds = [4, 7]\n"
                                  "budget = 50\n"
                                  "envs = [\"C\"]\n",
                              "t.toml");
  CHECK(spec.name == "s");
  REQUIRE(spec.entries.size() == 2);
  const Entry& q = spec.entries[0];
  CHECK(q.label == "QWR-LSE");
  CHECK(q.algo == "qwr");
  CHECK(q.preset == "quick");
  // overrides come in key order with values as parameter text
  const core::Overrides expected = {{"aggregate", "lse"},
                                    {"hidden", "256,128"},
                                    {"n_samples", "8"},
                                    {"normalize", "true"},
                                    {"temperature", "0.5"}};
  CHECK(q.overrides == expected);
  CHECK(q.envs == std::vector<std::string>{"A", "B"});
  CHECK(q.seeds == std::vector<uint64_t>{0, 1, 2});
  CHECK(q.budget_steps == 1000);
  CHECK(q.where == "t.toml:5:1");
  const Entry& r = spec.entries[1];
  CHECK(r.preset == "defaults");  // no preset key: the declared defaults
  CHECK(r.overrides.empty());
  CHECK(r.seeds == std::vector<uint64_t>{4, 7});
  CHECK(r.budget_steps == 50);
  CHECK(r.envs == std::vector<std::string>{"C"});
}

TEST_CASE("An entry without a preset, or with preset = \"\", names the defaults preset") {
  // spec.h promises the algorithm's declared defaults, which every algorithm has as `defaults`
  // (algorithms/registry.h), so that the plan, the run commands and the manifests all name it
  const Spec spec = ParseSpec(std::string(kHead) +
                                  "[[entry]]\nlabel = \"a\"\nalgo = \"awr\"\n"
                                  "[[entry]]\nlabel = \"b\"\nalgo = \"awr\"\npreset = \"\"\n"
                                  "[[entry]]\nlabel = \"c\"\nalgo = \"awr\"\npreset = \"trax\"\n",
                              "t.toml");
  REQUIRE(spec.entries.size() == 3);
  CHECK(spec.entries[0].preset == core::kDefaultsPreset);
  CHECK(spec.entries[1].preset == core::kDefaultsPreset);
  CHECK(spec.entries[2].preset == "trax");
}

TEST_CASE("A TOML syntax error reports file, line and column") {
  // line 5, column 10 is the second '='
  const std::string message = ErrorOf(std::string(kHead) + "budget = = 5\n");
  CHECK_THAT(message, Catch::StartsWith("t.toml:5:10: TOML syntax error"));
}

// issue 26, item 9: a 300-character label used to abort the sweep at its first cell (its log
// file name too long); item 10: a whitespace-only label was accepted
TEST_CASE("A label that is too long, blank or holds a control character is refused where it is") {
  auto entry = [](const std::string& label) {
    return std::string(kHead) + "[[entry]]\nlabel = \"" + label + "\"\nalgo = \"qwr\"\n";
  };
  CHECK_THAT(ErrorOf(entry(std::string(300, 'x'))),
             Catch::StartsWith("t.toml:6:9: label '") && Catch::Contains("is 300 bytes long"));
  CHECK_THAT(ErrorOf(entry("   ")), Catch::Contains("starts or ends with a space"));
  CHECK_THAT(ErrorOf(entry("a\\tb")), Catch::Contains("control character"));
  CHECK(ErrorOf(entry(std::string(100, 'x'))).empty());
  CHECK(ErrorOf(entry("AWR (matched)")).empty());
}

TEST_CASE("An unknown top-level key names its position and the nearest valid key") {
  const std::string message = ErrorOf(
      "name = \"s\"\n"
      "envs = [\"A\"]\n"
      "  seed = 3\n"
      "budget = 10\n"
      "[[entry]]\nlabel = \"x\"\nalgo = \"y\"\n");
  CHECK_THAT(message, Catch::StartsWith("t.toml:3:3: unknown top-level key 'seed'"));
  CHECK_THAT(message, Catch::Contains("did you mean 'seeds'?"));
}

TEST_CASE("An unknown entry key names the nearest valid entry key") {
  const std::string message = ErrorOf(std::string(kHead) +
                                      "[[entry]]\n"
                                      "label = \"x\"\n"
                                      "algo = \"y\"\n"
                                      "[entry.overides]\n"
                                      "a = 1\n");
  CHECK_THAT(message, Catch::StartsWith("t.toml:8:8: unknown entry key 'overides'"));
  CHECK_THAT(message, Catch::Contains("did you mean 'overrides'?"));
}

TEST_CASE("A value of the wrong type is reported at the value with the key") {
  const std::string message = ErrorOf(
      "name = \"s\"\nenvs = [\"A\"]\nseeds = 2\n"
      "budget = \"big\"\n"
      "[[entry]]\nlabel = \"x\"\nalgo = \"y\"\n");
  CHECK_THAT(message, Catch::StartsWith("t.toml:4:10: 'budget' must be a positive integer"));
  CHECK_THAT(ErrorOf(std::string(kHead) + "[[entry]]\nlabel = 3\nalgo = \"y\"\n"),
             Catch::StartsWith("t.toml:6:9: 'label' must be a string, got an integer"));
  CHECK_THAT(ErrorOf(std::string(kHead) +
                     "[[entry]]\nlabel = \"x\"\nalgo = \"y\"\n[entry.overrides]\nk = {a = 1}\n"),
             Catch::StartsWith("t.toml:9:5: value of 'k' must be a string"));
}

TEST_CASE("A missing key is reported at its entry") {
  const std::string message =
      ErrorOf(std::string(kHead) + "\n[[entry]]\nlabel = \"x\"\npreset = \"p\"\n");
  CHECK_THAT(message, Catch::StartsWith("t.toml:6:1: entry is missing key 'algo'"));
  CHECK_THAT(ErrorOf("envs = [\"A\"]\n"), Catch::Contains("missing key 'name'"));
  CHECK_THAT(ErrorOf("name = \"s\"\nseeds = 1\nbudget = 5\n[[entry]]\nlabel = \"x\"\n"
                     "algo = \"y\"\n"),
             Catch::StartsWith("t.toml:4:1: entry has no 'envs'"));
}

TEST_CASE("Seeds, envs, grids and labels reject empty, negative and duplicate values") {
  CHECK_THAT(ErrorOf("name = \"s\"\nenvs = [\"A\"]\nseeds = 0\nbudget = 1\n"),
             Catch::StartsWith("t.toml:3:9: 'seeds' as a count must be in [1,"));
  CHECK_THAT(ErrorOf("name = \"s\"\nenvs = [\"A\"]\nseeds = [1, -2]\nbudget = 1\n"),
             Catch::StartsWith("t.toml:3:13: 'seeds' entries must be non-negative"));
  CHECK_THAT(ErrorOf("name = \"s\"\nenvs = [\"A\", \"A\"]\nseeds = 1\nbudget = 1\n"),
             Catch::StartsWith("t.toml:2:14: environment 'A' is listed twice"));
  CHECK_THAT(ErrorOf(std::string(kHead) + "[[entry]]\nlabel = \"x\"\nalgo = \"y\"\n"
                                          "[[entry]]\nlabel = \"x\"\nalgo = \"z\"\n"),
             Catch::StartsWith("t.toml:9:9: label 'x' is used by two entries"));
  CHECK_THAT(ErrorOf(std::string(kHead) + "[[entry]]\nlabel = \"x\"\nalgo = \"y\"\n"
                                          "[entry.grid]\nlr = []\n"),
             Catch::StartsWith("t.toml:9:6: grid 'lr' must be a non-empty array"));
  CHECK_THAT(ErrorOf(std::string(kHead) + "[[entry]]\nlabel = \"x\"\nalgo = \"y\"\n"
                                          "[entry.overrides]\nlr = 1\n[entry.grid]\nlr = [1, 2]\n"),
             Catch::StartsWith("t.toml:11:1: grid key 'lr' is also set in overrides"));
}

TEST_CASE("A grid keeps its axes in key order with values as parameter text") {
  const Spec spec = ParseSpec(std::string(kHead) +
                                  "[[entry]]\nlabel = \"x\"\nalgo = \"y\"\n"
                                  "[entry.grid]\n"
                                  "temperature = [0.5, 2.0]\n"
                                  "aggregate = [\"lse\", \"max\"]\n",
                              "t.toml");
  REQUIRE(spec.entries[0].grid.size() == 2);
  CHECK(spec.entries[0].grid[0].key == "aggregate");
  CHECK(spec.entries[0].grid[0].values == std::vector<std::string>{"lse", "max"});
  CHECK(spec.entries[0].grid[1].key == "temperature");
  CHECK(spec.entries[0].grid[1].values == std::vector<std::string>{"0.5", "2"});
}

TEST_CASE("A sweep file that cannot be read is a usage error naming it") {
  CHECK_THROWS_WITH(ParseSpecFile("/nonexistent/sweep.toml"),
                    Catch::Contains("/nonexistent/sweep.toml"));
}

TEST_CASE("The shipped sweep files parse") {
  for (const char* name : {"quick", "paper-mujoco", "minatar", "degenerate"}) {
    INFO(name);
    const Spec spec = ParseSpecFile(std::string(QWR_SOURCE_DIR) + "/sweeps/" + name + ".toml");
    CHECK(spec.name == name);
    CHECK_FALSE(spec.entries.empty());
  }
}

TEST_CASE("A sweep name that is not one plain path component is refused at its position") {
  const std::vector<std::string> bad = {"../../../tmp/x", "a/b",         "..",
                                        ".hidden",        "-x",          "x y",
                                        "tab\there",      "esc\x1b[31m", std::string(101, 'a')};
  for (const std::string& name : bad) {
    INFO(name);
    std::string text = kHead;
    text.replace(text.find("\"s\""), 3, "\"" + name + "\"");
    // TOML basic strings need escapes for control characters
    if (name.find('\t') != std::string::npos || name.find('\x1b') != std::string::npos) {
      text = "name = \"" +
             std::string(name.find('\t') != std::string::npos ? "tab\\there" : "esc\\u001b[31m") +
             "\"\n" + std::string(kHead).substr(std::string(kHead).find('\n') + 1);
    }
    text += "[[entry]]\nlabel = \"L\"\nalgo = \"qwr\"\n";
    const std::string error = ErrorOf(text);
    CHECK_THAT(error, Catch::Contains("t.toml:1:"));
    CHECK_THAT(error, Catch::Contains("plain name"));
    CHECK(error.find('\x1b') == std::string::npos);
  }
  for (const std::string name : {"quick", "paper-mujoco", "v1.2_b"}) {  // NOLINT
    std::string text = kHead;
    text.replace(text.find("\"s\""), 3, "\"" + name + "\"");
    text += "[[entry]]\nlabel = \"L\"\nalgo = \"qwr\"\n";
    CHECK(ErrorOf(text).empty());
  }
}

}  // namespace
}  // namespace qwr::sweeps
