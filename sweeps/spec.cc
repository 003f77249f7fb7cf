#include "sweeps/spec.h"

#include <fmt/format.h>
#include <toml++/toml.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <system_error>

#include "core/error.h"
#include "core/label.h"
#include "core/strings.h"

namespace qwr::sweeps {
namespace {

constexpr int64_t kMaxSeedCount = 100000;

const std::vector<std::string>& TopKeys() {
  static const std::vector<std::string> keys = {"name",  "description", "envs",
                                                "seeds", "budget",      "entry"};
  return keys;
}

const std::vector<std::string>& EntryKeys() {
  static const std::vector<std::string> keys = {"label", "algo",  "preset", "overrides",    "grid",
                                                "envs",  "seeds", "budget", "env_overrides"};
  return keys;
}

// error reporting with positions from toml++ source regions
class Context {
 public:
  explicit Context(std::string source) : source_(std::move(source)) {}

  std::string Where(const toml::source_region& r) const {
    return fmt::format("{}:{}:{}", source_, r.begin.line, r.begin.column);
  }
  [[noreturn]] void Fail(const toml::source_region& r, std::string_view message) const {
    throw core::UsageError(fmt::format("{}: {}", Where(r), message));
  }
  const std::string& source() const { return source_; }

 private:
  std::string source_;
};

const char* TypeName(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::string:
      return "a string";
    case toml::node_type::integer:
      return "an integer";
    case toml::node_type::floating_point:
      return "a float";
    case toml::node_type::boolean:
      return "a boolean";
    case toml::node_type::array:
      return "an array";
    case toml::node_type::table:
      return "a table";
    default:
      return "a date/time";
  }
}

void CheckKeys(const Context& ctx, const toml::table& table, const std::vector<std::string>& valid,
               std::string_view what) {
  for (auto&& [key, node] : table) {
    const std::string name(key.str());
    if (std::find(valid.begin(), valid.end(), name) == valid.end()) {
      ctx.Fail(key.source(),
               fmt::format("unknown {} key '{}' (did you mean '{}'?); valid: {}", what, name,
                           core::Nearest(name, valid), core::Join(valid)));
    }
  }
}

std::string GetString(const Context& ctx, const toml::node& node, std::string_view key,
                      bool allow_empty) {
  const auto* s = node.as_string();
  if (s == nullptr) {
    ctx.Fail(node.source(), fmt::format("'{}' must be a string, got {}", key, TypeName(node)));
  }
  if (!allow_empty && s->get().empty()) {
    ctx.Fail(node.source(), fmt::format("'{}' must not be empty", key));
  }
  return s->get();
}

std::vector<std::string> GetEnvs(const Context& ctx, const toml::node& node) {
  const auto* arr = node.as_array();
  if (arr == nullptr || arr->empty()) {
    ctx.Fail(node.source(), fmt::format("'envs' must be a non-empty array of environment names, "
                                        "got {}",
                                        arr ? "an empty array" : TypeName(node)));
  }
  std::vector<std::string> envs;
  for (const toml::node& item : *arr) {
    std::string env = GetString(ctx, item, "envs", /*allow_empty=*/false);
    if (std::find(envs.begin(), envs.end(), env) != envs.end()) {
      ctx.Fail(item.source(), fmt::format("environment '{}' is listed twice in 'envs'", env));
    }
    envs.push_back(std::move(env));
  }
  return envs;
}

std::vector<uint64_t> GetSeeds(const Context& ctx, const toml::node& node) {
  // a count n means seeds 0..n-1
  if (const auto* count = node.as_integer()) {
    const int64_t n = count->get();
    if (n < 1 || n > kMaxSeedCount) {
      ctx.Fail(node.source(),
               fmt::format("'seeds' as a count must be in [1, {}], got {}", kMaxSeedCount, n));
    }
    std::vector<uint64_t> seeds(static_cast<size_t>(n));
    for (int64_t i = 0; i < n; ++i) seeds[static_cast<size_t>(i)] = static_cast<uint64_t>(i);
    return seeds;
  }
  const auto* arr = node.as_array();
  if (arr == nullptr || arr->empty()) {
    ctx.Fail(node.source(),
             fmt::format("'seeds' must be a count or a non-empty array of integers, got {}",
                         arr ? "an empty array" : TypeName(node)));
  }
  std::vector<uint64_t> seeds;
  for (const toml::node& item : *arr) {
    const auto* v = item.as_integer();
    if (v == nullptr || v->get() < 0) {
      ctx.Fail(item.source(), fmt::format("'seeds' entries must be non-negative integers, got {}",
                                          v ? std::to_string(v->get()) : TypeName(item)));
    }
    const auto seed = static_cast<uint64_t>(v->get());
    if (std::find(seeds.begin(), seeds.end(), seed) != seeds.end()) {
      ctx.Fail(item.source(), fmt::format("seed {} is listed twice in 'seeds'", seed));
    }
    seeds.push_back(seed);
  }
  return seeds;
}

int64_t GetBudget(const Context& ctx, const toml::node& node) {
  const auto* v = node.as_integer();
  if (v == nullptr || v->get() < 1) {
    ctx.Fail(node.source(), fmt::format("'budget' must be a positive integer (env steps), got {}",
                                        v ? std::to_string(v->get()) : TypeName(node)));
  }
  return v->get();
}

// an override value as the text the parameter parsers accept
std::string ValueText(const Context& ctx, const toml::node& node, std::string_view key) {
  if (const auto* s = node.as_string()) return s->get();
  if (const auto* i = node.as_integer()) return std::to_string(i->get());
  if (const auto* d = node.as_floating_point()) return core::FormatDouble(d->get());
  if (const auto* b = node.as_boolean()) return b->get() ? "true" : "false";
  if (const auto* arr = node.as_array()) {
    // a list parameter: integers joined by commas
    std::vector<std::string> items;
    for (const toml::node& item : *arr) {
      const auto* i = item.as_integer();
      if (i == nullptr) {
        ctx.Fail(item.source(),
                 fmt::format("list value of '{}' must hold integers, got {}", key, TypeName(item)));
      }
      items.push_back(std::to_string(i->get()));
    }
    return core::Join(items, ",");
  }
  ctx.Fail(node.source(),
           fmt::format("value of '{}' must be a string, number, boolean or list of integers, "
                       "got {}",
                       key, TypeName(node)));
}

const toml::table& GetTable(const Context& ctx, const toml::node& node, std::string_view key) {
  const auto* t = node.as_table();
  if (t == nullptr) {
    ctx.Fail(node.source(), fmt::format("'{}' must be a table, got {}", key, TypeName(node)));
  }
  return *t;
}

// sweep-level values an entry inherits unless it sets its own
struct Defaults {
  std::vector<std::string> envs;
  std::vector<uint64_t> seeds;
  int64_t budget_steps = 0;
  bool has_envs = false, has_seeds = false, has_budget = false;
};

Entry ParseEntry(const Context& ctx, const toml::table& table, const Defaults& defaults) {
  CheckKeys(ctx, table, EntryKeys(), "entry");
  Entry e;
  e.where = ctx.Where(table.source());
  auto required = [&](std::string_view key) -> const toml::node& {
    const toml::node* n = table.get(key);
    if (n == nullptr) ctx.Fail(table.source(), fmt::format("entry is missing key '{}'", key));
    return *n;
  };
  e.label = GetString(ctx, required("label"), "label", /*allow_empty=*/false);
  if (const std::string problem = core::LabelProblem(e.label); !problem.empty()) {
    ctx.Fail(required("label").source(),
             fmt::format("label '{}' {}", core::TerminalSafe(e.label), problem));
  }
  e.algo = GetString(ctx, required("algo"), "algo", /*allow_empty=*/false);
  if (const toml::node* n = table.get("preset")) {
    e.preset = GetString(ctx, *n, "preset", /*allow_empty=*/true);
  }
  // no preset is the declared defaults, which every algorithm has under this name
  if (e.preset.empty()) e.preset = core::kDefaultsPreset;

  // overrides: toml++ tables iterate in key order, which keeps the order stable
  if (const toml::node* n = table.get("overrides")) {
    for (auto&& [key, value] : GetTable(ctx, *n, "overrides")) {
      const std::string name(key.str());
      e.overrides.emplace_back(name, ValueText(ctx, value, name));
    }
  }
  // the environment's options, validated (per env) when a cell is resolved
  if (const toml::node* n = table.get("env_overrides")) {
    for (auto&& [key, value] : GetTable(ctx, *n, "env_overrides")) {
      const std::string name(key.str());
      e.env_overrides.emplace_back(name, ValueText(ctx, value, name));
    }
  }
  if (const toml::node* n = table.get("grid")) {
    for (auto&& [key, value] : GetTable(ctx, *n, "grid")) {
      const std::string name(key.str());
      for (const auto& [k, v] : e.overrides) {
        if (k == name) {
          ctx.Fail(
              key.source(),
              fmt::format("grid key '{}' is also set in overrides; set it in one place", name));
        }
      }
      const auto* arr = value.as_array();
      if (arr == nullptr || arr->empty()) {
        ctx.Fail(value.source(),
                 fmt::format("grid '{}' must be a non-empty array of values, got {}", name,
                             arr ? "an empty array" : TypeName(value)));
      }
      GridAxis axis{name, {}};
      for (const toml::node& item : *arr) {
        std::string text = ValueText(ctx, item, name);
        if (std::find(axis.values.begin(), axis.values.end(), text) != axis.values.end()) {
          ctx.Fail(item.source(), fmt::format("grid '{}' lists value '{}' twice", name, text));
        }
        axis.values.push_back(std::move(text));
      }
      e.grid.push_back(std::move(axis));
    }
  }

  // environments, seeds and budget: the entry's own, else the sweep's
  const toml::node* envs = table.get("envs");
  const toml::node* seeds = table.get("seeds");
  const toml::node* budget = table.get("budget");
  if (envs == nullptr && !defaults.has_envs) {
    ctx.Fail(table.source(), "entry has no 'envs' and the sweep sets none");
  }
  if (seeds == nullptr && !defaults.has_seeds) {
    ctx.Fail(table.source(), "entry has no 'seeds' and the sweep sets none");
  }
  if (budget == nullptr && !defaults.has_budget) {
    ctx.Fail(table.source(), "entry has no 'budget' and the sweep sets none");
  }
  e.envs = envs ? GetEnvs(ctx, *envs) : defaults.envs;
  e.seeds = seeds ? GetSeeds(ctx, *seeds) : defaults.seeds;
  e.budget_steps = budget ? GetBudget(ctx, *budget) : defaults.budget_steps;
  return e;
}

}  // namespace

Spec ParseSpec(std::string_view text, std::string_view source) {
  const Context ctx{std::string(source)};
  toml::table root;
  try {
    root = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    ctx.Fail(e.source(), fmt::format("TOML syntax error: {}", e.description()));
  }
  CheckKeys(ctx, root, TopKeys(), "top-level");

  Spec spec;
  spec.source = std::string(source);
  const toml::node* name = root.get("name");
  if (name == nullptr) {
    throw core::UsageError(fmt::format("{}:1:1: sweep is missing key 'name'", source));
  }
  spec.name = GetString(ctx, *name, "name", /*allow_empty=*/false);
  // the name becomes a folder (<db>.logs/<name>): one plain path component, nothing more
  {
    const bool plain =
        spec.name.size() <= 100 && spec.name.front() != '.' && spec.name.front() != '-' &&
        std::all_of(spec.name.begin(), spec.name.end(), [](char c) {
          return std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-';
        });
    if (!plain) {
      ctx.Fail(name->source(),
               fmt::format("sweep name '{}' must be a plain name: letters, digits, '.', '_' and "
                           "'-', not starting with '.' or '-', at most 100 characters (it names "
                           "the sweep's log folder)",
                           core::TerminalSafe(spec.name)));
    }
  }
  if (const toml::node* d = root.get("description")) {
    spec.description = GetString(ctx, *d, "description", /*allow_empty=*/true);
  }

  Defaults defaults;
  if (const toml::node* n = root.get("envs")) {
    defaults.envs = GetEnvs(ctx, *n);
    defaults.has_envs = true;
  }
  if (const toml::node* n = root.get("seeds")) {
    defaults.seeds = GetSeeds(ctx, *n);
    defaults.has_seeds = true;
  }
  if (const toml::node* n = root.get("budget")) {
    defaults.budget_steps = GetBudget(ctx, *n);
    defaults.has_budget = true;
  }

  const toml::node* entries = root.get("entry");
  if (entries == nullptr) {
    throw core::UsageError(fmt::format(
        "{}:1:1: sweep has no [[entry]] tables (each names a label and an algo)", source));
  }
  const auto* arr = entries->as_array();
  if (arr == nullptr || !arr->is_array_of_tables() || arr->empty()) {
    ctx.Fail(entries->source(), "'entry' must be an array of tables ([[entry]])");
  }
  std::set<std::string> labels;
  for (const toml::node& item : *arr) {
    Entry e = ParseEntry(ctx, *item.as_table(), defaults);
    if (!labels.insert(e.label).second) {
      ctx.Fail(item.as_table()->get("label")->source(),
               fmt::format("label '{}' is used by two entries", e.label));
    }
    spec.entries.push_back(std::move(e));
  }
  return spec;
}

Spec ParseSpecFile(const std::string& path) {
  // a folder opens as an empty stream: say what it is, not that its text lacks a name
  if (std::error_code ec; std::filesystem::is_directory(path, ec)) {
    throw core::UsageError(
        fmt::format("sweep file '{}' is a folder; pass a sweep's TOML file (e.g. sweeps/*.toml)",
                    core::TerminalSafe(path)));
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw core::UsageError(fmt::format("cannot read sweep file '{}'", path));
  std::ostringstream text;
  text << in.rdbuf();
  return ParseSpec(text.str(), path);
}

}  // namespace qwr::sweeps
