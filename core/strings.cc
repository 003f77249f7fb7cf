#include "core/strings.h"

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <cstdlib>

#include "core/error.h"

namespace qwr::core {

int EditDistance(std::string_view a, std::string_view b) {
  std::vector<int> prev(b.size() + 1), cur(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) prev[j] = static_cast<int>(j);
  for (size_t i = 1; i <= a.size(); ++i) {
    cur[0] = static_cast<int>(i);
    for (size_t j = 1; j <= b.size(); ++j) {
      const bool same = std::tolower(static_cast<unsigned char>(a[i - 1])) ==
                        std::tolower(static_cast<unsigned char>(b[j - 1]));
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (same ? 0 : 1)});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

std::string Nearest(std::string_view name, const std::vector<std::string>& candidates) {
  std::string best;
  int best_distance = 1 << 30;
  for (const auto& c : candidates) {
    const int d = EditDistance(name, c);
    if (d < best_distance) {
      best_distance = d;
      best = c;
    }
  }
  return best;
}

std::string Lowercase(std::string_view text) {
  std::string out(text);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

std::string Join(const std::vector<std::string>& items, std::string_view sep) {
  std::string out;
  for (size_t i = 0; i < items.size(); ++i) {
    if (i > 0) out += sep;
    out += items[i];
  }
  return out;
}

void ThrowUnknown(std::string_view what, std::string_view name,
                  const std::vector<std::string>& valid) {
  std::string msg = "unknown " + std::string(what) + " '" + std::string(name) + "'";
  if (!valid.empty()) msg += " (did you mean '" + Nearest(name, valid) + "'?)";
  msg += "; valid: " + Join(valid);
  throw UsageError(msg);
}

namespace {

// The length of the UTF-8 sequence at the start of `text` if it encodes a C1 control (U+0080 to
// U+009F: 8-bit CSI, OSC) or a bidirectional override, embedding, isolate or mark (U+061C,
// U+200E, U+200F, U+202A to U+202E, U+2066 to U+2069, which reorder the text printed after
// them), with its code point in `code`; 0 for anything else.
size_t HiddenControl(std::string_view text, uint32_t& code) {
  const auto byte = [&](size_t k) {
    return k < text.size() ? static_cast<unsigned char>(text[k]) : 0u;
  };
  if (byte(0) == 0xc2 && byte(1) >= 0x80 && byte(1) <= 0x9f) {
    code = byte(1);
    return 2;
  }
  if (byte(0) == 0xd8 && byte(1) == 0x9c) {
    code = 0x61c;
    return 2;
  }
  if (byte(0) != 0xe2) return 0;
  code = 0x2000 + ((byte(1) & 0x3f) << 6) + (byte(2) & 0x3f);
  const bool mark = byte(1) == 0x80 && (byte(2) == 0x8e || byte(2) == 0x8f);
  const bool embedding = byte(1) == 0x80 && byte(2) >= 0xaa && byte(2) <= 0xae;
  const bool isolate = byte(1) == 0x81 && byte(2) >= 0xa6 && byte(2) <= 0xa9;
  return mark || embedding || isolate ? 3 : 0;
}

}  // namespace

std::string TerminalSafe(std::string_view text) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out;
  out.reserve(text.size());
  for (size_t i = 0; i < text.size(); ++i) {
    const auto u = static_cast<unsigned char>(text[i]);
    uint32_t code = 0;
    if (u < 0x20 || u == 0x7f) {
      out += "\\x";
      out += kHex[u >> 4];
      out += kHex[u & 15];
    } else if (const size_t length = HiddenControl(text.substr(i), code); length > 0) {
      out += "\\u";
      for (int shift = 12; shift >= 0; shift -= 4) out += kHex[(code >> shift) & 15];
      i += length - 1;
    } else {
      out += text[i];
    }
  }
  return out;
}

std::string CsvSafe(std::string_view text) {
  if (text.empty() || std::string_view("=+-@\t\r").find(text.front()) == std::string_view::npos) {
    return std::string(text);
  }
  // numbers stay numbers: -3.5, +2, -1e-9, -inf
  const std::string copy(text);
  char* end = nullptr;
  std::strtod(copy.c_str(), &end);
  if (end == copy.c_str() + copy.size() && copy.size() > 1) return copy;
  return "'" + copy;
}

std::string CsvField(std::string_view raw) {
  const std::string value = CsvSafe(raw);
  if (value.find_first_of(",\"\r\n") == std::string::npos) return value;
  std::string out = "\"";
  for (char c : value) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

std::string CsvLine(const std::vector<std::string>& fields) {
  std::string line;
  for (size_t i = 0; i < fields.size(); ++i) line += (i ? "," : "") + CsvField(fields[i]);
  return line + "\n";
}

}  // namespace qwr::core
