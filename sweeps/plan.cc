#include "sweeps/plan.h"

#include <fmt/format.h>
#include <toml++/toml.h>

#include <algorithm>
#include <limits>
#include <map>
#include <sstream>

#include "core/error.h"
#include "core/serialize.h"

namespace qwr::sweeps {
namespace {

constexpr std::string_view kManifestFormat = "qwr-manifest";
constexpr int64_t kManifestVersion = 1;

// every point of an entry's grid as (overrides appended, label suffix); one empty point when the
// entry has no grid
std::vector<std::pair<core::Overrides, std::string>> GridPoints(const Entry& e) {
  std::vector<std::pair<core::Overrides, std::string>> points = {{{}, ""}};
  for (const GridAxis& axis : e.grid) {
    std::vector<std::pair<core::Overrides, std::string>> next;
    for (const auto& [overrides, suffix] : points) {
      for (const std::string& v : axis.values) {
        core::Overrides o = overrides;
        o.emplace_back(axis.key, v);
        next.emplace_back(std::move(o), suffix + " " + axis.key + "=" + v);
      }
    }
    points = std::move(next);
  }
  return points;
}

[[noreturn]] void Corrupt(std::string_view source, std::string_view what) {
  throw core::RuntimeError(fmt::format("manifest '{}': {}", source, what));
}

std::string NeedString(const toml::table& t, std::string_view key, std::string_view source,
                       int index) {
  const auto* v = t.get_as<std::string>(key);
  if (v == nullptr) Corrupt(source, fmt::format("cell {} has no string '{}'", index, key));
  return v->get();
}

int64_t NeedInt(const toml::table& t, std::string_view key, std::string_view source, int index) {
  const auto* v = t.get_as<int64_t>(key);
  if (v == nullptr) Corrupt(source, fmt::format("cell {} has no integer '{}'", index, key));
  return v->get();
}

// [[key, value], ...] of a manifest cell
core::Overrides Pairs(const toml::array& array, std::string_view source, int index) {
  core::Overrides out;
  for (const toml::node& o : array) {
    const auto* pair = o.as_array();
    if (pair == nullptr || pair->size() != 2 || !(*pair)[0].is_string() ||
        !(*pair)[1].is_string()) {
      Corrupt(source, fmt::format("cell {} has a malformed override (want [key, value])", index));
    }
    out.emplace_back((*pair)[0].as_string()->get(), (*pair)[1].as_string()->get());
  }
  return out;
}

}  // namespace

int64_t CountCells(const Spec& spec) {
  constexpr int64_t kMax = std::numeric_limits<int64_t>::max();
  auto times = [](int64_t a, int64_t b) { return (b != 0 && a > kMax / b) ? kMax : a * b; };
  int64_t total = 0;
  for (const Entry& e : spec.entries) {
    int64_t n = 1;
    for (const GridAxis& axis : e.grid) n = times(n, static_cast<int64_t>(axis.values.size()));
    n = times(n, static_cast<int64_t>(e.envs.size()));
    n = times(n, static_cast<int64_t>(e.seeds.size()));
    total = total > kMax - n ? kMax : total + n;
  }
  return total;
}

Plan MakePlan(const Spec& spec, const Resolver& resolve) {
  if (const int64_t cells = CountCells(spec); cells > kMaxCells) {
    throw core::UsageError(fmt::format(
        "{}: the sweep has {} cells, more than the limit of {}; split it into smaller sweeps",
        spec.source,
        cells == std::numeric_limits<int64_t>::max() ? "more than 9.2e18" : std::to_string(cells),
        kMaxCells));
  }
  Plan plan;
  plan.name = spec.name;
  std::map<std::string, std::string> seen;  // run id -> first cell's description
  for (const Entry& e : spec.entries) {
    for (const auto& [grid_overrides, suffix] : GridPoints(e)) {
      core::Overrides overrides = e.overrides;
      overrides.insert(overrides.end(), grid_overrides.begin(), grid_overrides.end());
      const std::string label = e.label + suffix;
      for (const std::string& env : e.envs) {
        for (uint64_t seed : e.seeds) {
          Cell c;
          c.index = static_cast<int>(plan.cells.size());
          c.label = label;
          c.algo = e.algo;
          c.preset = e.preset;
          c.overrides = overrides;
          c.env_overrides = e.env_overrides;
          c.env = env;
          c.seed = seed;
          c.budget_steps = e.budget_steps;
          ResolvedCell r;
          try {
            r = resolve(c.algo, c.preset, c.overrides, c.env_overrides, c.env, c.seed);
          } catch (const std::exception& ex) {
            throw core::UsageError(
                fmt::format("{}: entry '{}' on {}: {}", e.where, label, env, ex.what()));
          }
          c.settings = std::move(r.settings);
          c.run_id = std::move(r.run_id);
          const std::string description = fmt::format("'{}' on {} seed {}", label, env, seed);
          if (auto [it, fresh] = seen.emplace(c.run_id, description); !fresh) {
            throw core::UsageError(fmt::format(
                "{}: {} resolves to the same run ({}) as {}; give the entries different settings",
                e.where, description, c.run_id, it->second));
          }
          plan.cells.push_back(std::move(c));
        }
      }
    }
  }
  return plan;
}

std::string ManifestText(const Plan& plan) {
  toml::table root;
  root.insert("format", std::string(kManifestFormat));
  root.insert("version", kManifestVersion);
  root.insert("name", plan.name);
  root.insert("count", static_cast<int64_t>(plan.cells.size()));
  toml::array cells;
  for (const Cell& c : plan.cells) {
    if (c.seed > static_cast<uint64_t>(std::numeric_limits<int64_t>::max())) {
      throw core::RuntimeError(
          fmt::format("cell {}: seed {} does not fit a manifest", c.index, c.seed));
    }
    toml::array overrides;
    for (const auto& [k, v] : c.overrides) overrides.push_back(toml::array{k, v});
    toml::table t;
    t.insert("index", static_cast<int64_t>(c.index));
    t.insert("label", c.label);
    t.insert("algo", c.algo);
    t.insert("preset", c.preset);
    t.insert("overrides", std::move(overrides));
    if (!c.env_overrides.empty()) {
      toml::array env_overrides;
      for (const auto& [k, v] : c.env_overrides) env_overrides.push_back(toml::array{k, v});
      t.insert("env_overrides", std::move(env_overrides));
    }
    t.insert("env", c.env);
    t.insert("seed", static_cast<int64_t>(c.seed));
    t.insert("budget", c.budget_steps);
    t.insert("run_id", c.run_id);
    t.insert("settings", c.settings);
    cells.push_back(std::move(t));
  }
  root.insert("cell", std::move(cells));
  std::ostringstream out;
  out << "# qwr sweep manifest: one [[cell]] per Slurm array index; written by `qwr sweep`\n"
      << root << "\n";
  return out.str();
}

Plan ParseManifest(std::string_view text, std::string_view source) {
  toml::table root;
  try {
    root = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    Corrupt(source, fmt::format("line {}: {}", e.source().begin.line, e.description()));
  }
  const auto* format = root.get_as<std::string>("format");
  const auto* version = root.get_as<int64_t>("version");
  if (format == nullptr || format->get() != kManifestFormat) {
    Corrupt(source, "not a qwr manifest (no format = \"qwr-manifest\")");
  }
  if (version == nullptr || version->get() != kManifestVersion) {
    Corrupt(source, fmt::format("unsupported manifest version (this qwr reads version {})",
                                kManifestVersion));
  }
  Plan plan;
  const auto* name = root.get_as<std::string>("name");
  const auto* count = root.get_as<int64_t>("count");
  if (name == nullptr || count == nullptr) Corrupt(source, "missing 'name' or 'count'");
  plan.name = name->get();
  const auto* cells = root.get_as<toml::array>("cell");
  const size_t n = cells ? cells->size() : 0;
  if (static_cast<int64_t>(n) != count->get()) {
    Corrupt(source,
            fmt::format("holds {} cells but says count = {} (truncated?)", n, count->get()));
  }
  for (size_t i = 0; i < n; ++i) {
    const auto* t = (*cells)[i].as_table();
    const int index = static_cast<int>(i);
    if (t == nullptr) Corrupt(source, fmt::format("cell {} is not a table", i));
    Cell c;
    c.index = static_cast<int>(NeedInt(*t, "index", source, index));
    if (c.index != index) {
      Corrupt(source, fmt::format("cell at position {} has index {}", i, c.index));
    }
    c.label = NeedString(*t, "label", source, index);
    c.algo = NeedString(*t, "algo", source, index);
    c.preset = NeedString(*t, "preset", source, index);
    c.env = NeedString(*t, "env", source, index);
    const int64_t seed = NeedInt(*t, "seed", source, index);
    if (seed < 0) Corrupt(source, fmt::format("cell {} has a negative seed", i));
    c.seed = static_cast<uint64_t>(seed);
    c.budget_steps = NeedInt(*t, "budget", source, index);
    c.run_id = NeedString(*t, "run_id", source, index);
    c.settings = NeedString(*t, "settings", source, index);
    const auto* overrides = t->get_as<toml::array>("overrides");
    if (overrides == nullptr) Corrupt(source, fmt::format("cell {} has no 'overrides'", i));
    c.overrides = Pairs(*overrides, source, index);
    // optional: absent when the cell sets no environment option
    if (const toml::node* env_overrides = t->get("env_overrides")) {
      if (!env_overrides->is_array()) {
        Corrupt(source, fmt::format("cell {} has an 'env_overrides' that is not an array", i));
      }
      c.env_overrides = Pairs(*env_overrides->as_array(), source, index);
    }
    plan.cells.push_back(std::move(c));
  }
  return plan;
}

void WriteManifest(const Plan& plan, const std::string& path) {
  core::WriteFileAtomic(path, ManifestText(plan));
}

Plan ReadManifest(const std::string& path) { return ParseManifest(core::ReadFile(path), path); }

Cell ReadManifestCell(const std::string& path, int index) {
  Plan plan = ReadManifest(path);
  if (index < 0 || index >= static_cast<int>(plan.cells.size())) {
    throw core::UsageError(fmt::format("manifest '{}' has cells 0..{}; index {} is out of range",
                                       path, static_cast<int>(plan.cells.size()) - 1, index));
  }
  return std::move(plan.cells[static_cast<size_t>(index)]);
}

std::string DescribePlanStates(const Plan& plan,
                               const std::function<std::string(const Cell&)>& state) {
  // column widths from the content
  size_t label_w = 5, env_w = 3;
  for (const Cell& c : plan.cells) {
    label_w = std::max(label_w, c.label.size());
    env_w = std::max(env_w, c.env.size());
  }
  std::string out =
      fmt::format("{:>5}  {:<{}}  {:<{}}  {:>6}  {:>10}  {:<16}{}\n", "index", "label", label_w,
                  "env", env_w, "seed", "budget", "run id", state ? "  status" : "");
  std::vector<std::pair<std::string, int>> counts;  // first word of the status, in order seen
  for (const Cell& c : plan.cells) {
    std::string status;
    if (state) {
      status = state(c);
      const std::string word = status.substr(0, status.find(' '));
      auto it = std::find_if(counts.begin(), counts.end(),
                             [&](const auto& p) { return p.first == word; });
      if (it == counts.end()) {
        counts.emplace_back(word, 1);
      } else {
        ++it->second;
      }
      status = "  " + status;
    }
    out += fmt::format("{:>5}  {:<{}}  {:<{}}  {:>6}  {:>10}  {:<16}{}\n", c.index, c.label,
                       label_w, c.env, env_w, c.seed, c.budget_steps, c.run_id, status);
  }
  out += fmt::format("sweep '{}': {} cells", plan.name, plan.cells.size());
  if (state) {
    // every status but todo by its count, then what is left to run (all but done)
    int done = 0;
    for (const auto& [word, n] : counts) {
      if (word == "done") done = n;
      if (word != "todo") out += fmt::format(", {} {}", n, word);
    }
    out += fmt::format(", {} to run", static_cast<int>(plan.cells.size()) - done);
  }
  out += "\n";
  return out;
}

std::string DescribePlan(const Plan& plan, const std::function<bool(const Cell&)>& is_done) {
  if (!is_done) return DescribePlanStates(plan, {});
  return DescribePlanStates(plan, [&](const Cell& c) { return is_done(c) ? "done" : "todo"; });
}

}  // namespace qwr::sweeps
