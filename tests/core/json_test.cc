// The JSON text of `--json` (issue 24, item 4).
#include "core/json.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <string>

namespace qwr::core {
namespace {

TEST_CASE("JSON strings escape quotes, backslashes and every control character") {
  CHECK(JsonString("plain") == "\"plain\"");
  CHECK(JsonString("a\"b\\c") == "\"a\\\"b\\\\c\"");
  CHECK(JsonString("l1\nl2\r\t") == "\"l1\\nl2\\r\\t\"");
  CHECK(JsonString(std::string("\x1b]0;x\x07\x7f", 7)) == "\"\\u001b]0;x\\u0007\\u007f\"");
  CHECK(JsonString(std::string("a\0b", 3)) == "\"a\\u0000b\"");
  // UTF-8 passes as it is
  CHECK(JsonString("±") == "\"±\"");
}

TEST_CASE("JSON numbers read back to the same double; NaN and infinities are null") {
  CHECK(JsonNumber(216.8) == "216.8");
  CHECK(JsonNumber(100000) == "100000");
  CHECK(JsonNumber(-0.1) == "-0.1");
  CHECK(std::stod(JsonNumber(0.1 + 0.2)) == 0.1 + 0.2);
  CHECK(std::stod(JsonNumber(1e300)) == 1e300);
  CHECK(JsonNumber(NAN) == "null");
  CHECK(JsonNumber(INFINITY) == "null");
  CHECK(JsonNumber(-INFINITY) == "null");
}

TEST_CASE("JSON objects keep their keys in order; arrays join their items") {
  const std::string inner = JsonObject().Int("k", 1).Text();
  CHECK(JsonObject()
            .Str("run", "ab")
            .Num("eval", 1.5)
            .Int("steps", -3)
            .UInt("seed", UINT64_MAX)
            .Bool("done", true)
            .Null("missing")
            .Raw("inner", inner)
            .Text() ==
        "{\"run\":\"ab\",\"eval\":1.5,\"steps\":-3,\"seed\":18446744073709551615,\"done\":true,"
        "\"missing\":null,\"inner\":{\"k\":1}}");
  CHECK(JsonObject().Text() == "{}");
  CHECK(JsonArray({}) == "[]");
  CHECK(JsonArray({"1", "\"a\"", inner}) == "[1,\"a\",{\"k\":1}]");
}

}  // namespace
}  // namespace qwr::core
