#include "core/json.h"

#include <fmt/format.h>

#include <cmath>

namespace qwr::core {

std::string JsonString(std::string_view text) {
  std::string out = "\"";
  for (const char c : text) {
    const auto u = static_cast<unsigned char>(c);
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\r':
        out += "\\r";
        break;
      case '\t':
        out += "\\t";
        break;
      default:
        // the other control characters, and DEL for terminals that show the output
        if (u < 0x20 || u == 0x7f) {
          out += fmt::format("\\u{:04x}", u);
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

std::string JsonNumber(double v) {
  if (!std::isfinite(v)) return "null";
  // fmt's shortest round-trip form; integral values keep no ".0" and large ones an exponent,
  // both valid JSON
  return fmt::format("{}", v);
}

std::string JsonArray(const std::vector<std::string>& items) {
  std::string out = "[";
  for (size_t i = 0; i < items.size(); ++i) out += (i ? "," : "") + items[i];
  return out + "]";
}

JsonObject& JsonObject::Add(std::string_view key, std::string_view json) {
  if (!body_.empty()) body_ += ',';
  body_ += JsonString(key);
  body_ += ':';
  body_ += json;
  return *this;
}

JsonObject& JsonObject::Str(std::string_view key, std::string_view value) {
  return Add(key, JsonString(value));
}
JsonObject& JsonObject::Num(std::string_view key, double value) {
  return Add(key, JsonNumber(value));
}
JsonObject& JsonObject::Int(std::string_view key, int64_t value) {
  return Add(key, std::to_string(value));
}
JsonObject& JsonObject::UInt(std::string_view key, uint64_t value) {
  return Add(key, std::to_string(value));
}
JsonObject& JsonObject::Bool(std::string_view key, bool value) {
  return Add(key, value ? "true" : "false");
}
JsonObject& JsonObject::Null(std::string_view key) { return Add(key, "null"); }
JsonObject& JsonObject::Raw(std::string_view key, std::string_view json) { return Add(key, json); }

}  // namespace qwr::core
