#include "sweeps/filter.h"

#include <fmt/format.h>

#include <algorithm>
#include <set>

#include "core/error.h"
#include "core/strings.h"

namespace qwr::sweeps {
namespace {

const std::vector<std::string>& Keys() {
  static const std::vector<std::string> keys = {"label", "algo", "preset", "env", "seed"};
  return keys;
}

// the cell's value of `key`; for labels also the entry label (before the grid values)
std::vector<std::string> ValuesOf(const Cell& cell, const std::string& key) {
  if (key == "label") {
    const size_t space = cell.label.find(' ');
    if (space == std::string::npos) return {cell.label};
    return {cell.label, cell.label.substr(0, space)};
  }
  if (key == "algo") return {cell.algo};
  if (key == "preset") return {cell.preset};
  if (key == "env") return {cell.env};
  return {std::to_string(cell.seed)};
}

bool Accepts(const CellFilter& filter, const Cell& cell) {
  for (const std::string& have : ValuesOf(cell, filter.key)) {
    if (std::find(filter.values.begin(), filter.values.end(), have) != filter.values.end()) {
      return true;
    }
  }
  return false;
}

}  // namespace

CellFilter ParseCellFilter(std::string_view text) {
  const size_t eq = text.find('=');
  if (eq == std::string_view::npos) {
    throw core::UsageError(
        fmt::format("--only '{}': expected key=value[,value...] with key one "
                    "of {}",
                    text, core::Join(Keys(), ", ")));
  }
  CellFilter f;
  f.key = std::string(text.substr(0, eq));
  if (std::find(Keys().begin(), Keys().end(), f.key) == Keys().end()) {
    core::ThrowUnknown("--only key", f.key, Keys());
  }
  std::string_view rest = text.substr(eq + 1);
  while (true) {
    const size_t comma = rest.find(',');
    const std::string value(rest.substr(0, comma));
    if (value.empty()) {
      throw core::UsageError(fmt::format("--only '{}': an empty value", text));
    }
    f.values.push_back(value);
    if (comma == std::string_view::npos) break;
    rest = rest.substr(comma + 1);
  }
  return f;
}

Plan FilterPlan(const Plan& plan, const std::vector<CellFilter>& filters) {
  // every value must name something in the plan
  for (const CellFilter& f : filters) {
    std::set<std::string> existing;
    for (const Cell& c : plan.cells) {
      for (const std::string& v : ValuesOf(c, f.key)) existing.insert(v);
    }
    for (const std::string& v : f.values) {
      if (!existing.count(v)) {
        throw core::UsageError(fmt::format(
            "--only {}={}: no cell of sweep '{}' has {} '{}' (it has: {})", f.key, v, plan.name,
            f.key, v,
            core::Join(std::vector<std::string>(existing.begin(), existing.end()), ", ")));
      }
    }
  }
  Plan out = plan;
  out.cells.clear();
  for (const Cell& c : plan.cells) {
    bool keep = true;
    for (const CellFilter& f : filters) keep = keep && Accepts(f, c);
    if (keep) out.cells.push_back(c);
  }
  return out;
}

std::string DescribeFilters(const std::vector<CellFilter>& filters) {
  std::vector<std::string> parts;
  for (const CellFilter& f : filters) {
    parts.push_back(fmt::format("{} in {{{}}}", f.key, core::Join(f.values, ", ")));
  }
  return core::Join(parts, "; ");
}

}  // namespace qwr::sweeps
