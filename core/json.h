// JSON text for programs (the `--json` output of the CLI): objects built key by key, strings
// escaped per RFC 8259, numbers in their shortest form that reads back to the same double,
// non-finite numbers as null (JSON has no NaN).
#ifndef QWR_CORE_JSON_H_
#define QWR_CORE_JSON_H_

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace qwr::core {

// `text` as a JSON string literal, quotes included (control characters as \uXXXX).
std::string JsonString(std::string_view text);

// `v` as a JSON number, or null when it is not finite.
std::string JsonNumber(double v);

// The items (each already JSON) as one array.
std::string JsonArray(const std::vector<std::string>& items);

// One JSON object, its keys in the order added.
class JsonObject {
 public:
  JsonObject& Str(std::string_view key, std::string_view value);
  JsonObject& Num(std::string_view key, double value);
  JsonObject& Int(std::string_view key, int64_t value);
  JsonObject& UInt(std::string_view key, uint64_t value);
  JsonObject& Bool(std::string_view key, bool value);
  JsonObject& Null(std::string_view key);
  // a value that is already JSON (an object, an array)
  JsonObject& Raw(std::string_view key, std::string_view json);
  // {"k":v,...}
  std::string Text() const { return "{" + body_ + "}"; }

 private:
  JsonObject& Add(std::string_view key, std::string_view json);
  std::string body_;
};

}  // namespace qwr::core

#endif  // QWR_CORE_JSON_H_
