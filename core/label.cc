#include "core/label.h"

#include <fmt/format.h>

namespace qwr::core {

std::string LabelProblem(std::string_view label) {
  if (label.size() > kMaxLabelLength) {
    return fmt::format("is {} bytes long; a label has at most {}", label.size(), kMaxLabelLength);
  }
  for (const char c : label) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20 || u == 0x7f) return "holds a control character";
  }
  auto space = [](char c) { return c == ' '; };
  if (!label.empty() && (space(label.front()) || space(label.back()))) {
    return "starts or ends with a space (or is only spaces)";
  }
  return "";
}

}  // namespace qwr::core
