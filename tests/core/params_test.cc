#include "core/params.h"

#include <catch2/catch.hpp>

namespace qwr::core {
namespace {

enum class Mode { kFast, kSlow };
struct Toy {
  int margin = 3;
  double lr = 5e-4;
  bool normalize = true;
  Mode mode = Mode::kFast;
  std::vector<int> layers = {256, 256};
};

const ParamSpec<Toy>& ToySpec() {
  static const auto* spec = [] {
    auto* s = new ParamSpec<Toy>("toy");
    s->Int("margin", &Toy::margin, 1, 10, "horizon")
        .Double("lr", &Toy::lr, 0.0, 1.0, "learning rate")
        .Bool("normalize", &Toy::normalize, "normalize")
        .Enum("mode", &Toy::mode, {{"fast", Mode::kFast}, {"slow", Mode::kSlow}}, "mode")
        .IntList("layers", &Toy::layers, 1, 4096, "hidden sizes");
    return s;
  }();
  return *spec;
}

TEST_CASE("ParamSpec sets typed values from text") {
  Toy t;
  ToySpec().Apply(t, {{"margin", "5"},
                      {"lr", "1e-3"},
                      {"normalize", "false"},
                      {"mode", "slow"},
                      {"layers", "64,32"}});
  CHECK(t.margin == 5);
  CHECK(t.lr == 1e-3);
  CHECK(!t.normalize);
  CHECK(t.mode == Mode::kSlow);
  CHECK(t.layers == std::vector<int>{64, 32});
  CHECK(ToySpec().Get(t, "lr") == "0.001");
}

TEST_CASE("ParamSpec names the nearest valid key for an unknown one") {
  Toy t;
  CHECK_THROWS_WITH(ToySpec().Set(t, "margn", "2"),
                    Catch::Contains("'margn'") && Catch::Contains("did you mean 'margin'"));
}

TEST_CASE("ParamSpec rejects bad types and out-of-range values naming the range") {
  Toy t;
  CHECK_THROWS_WITH(ToySpec().Set(t, "margin", "abc"), Catch::Contains("[1, 10]"));
  CHECK_THROWS_WITH(ToySpec().Set(t, "margin", "11"), Catch::Contains("out of range [1, 10]"));
  CHECK_THROWS_WITH(ToySpec().Set(t, "lr", "2"), Catch::Contains("[0, 1]"));
  CHECK_THROWS_WITH(ToySpec().Set(t, "mode", "fats"), Catch::Contains("fast|slow"));
  CHECK_THROWS_AS(ToySpec().Set(t, "normalize", "maybe"), UsageError);
  CHECK(t.margin == 3);  // a rejected value changes nothing
}

TEST_CASE("ParamSpec describes defaults and gives a canonical text") {
  const auto info = ToySpec().Describe();
  REQUIRE(info.size() == 5);
  CHECK(info[0].name == "margin");
  CHECK(info[0].default_value == "3");
  CHECK(info[1].default_value == "0.0005");
  CHECK(ToySpec().Canonical(Toy{}) ==
        "margin=3\nlr=0.0005\nnormalize=true\nmode=fast\nlayers=256,256\n");
}

TEST_CASE("ParseAssignment splits key=value and rejects malformed text") {
  CHECK(ParseAssignment("a=b=c") == std::pair<std::string, std::string>{"a", "b=c"});
  CHECK_THROWS_AS(ParseAssignment("novalue"), UsageError);
  CHECK_THROWS_AS(ParseAssignment("=3"), UsageError);
}

}  // namespace
}  // namespace qwr::core
