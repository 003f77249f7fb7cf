// Declared parameter specs: one table per settings struct gives each field a name, type,
// default, range and doc, so that `qwr algos`, `--set` parsing, presets and the stored resolved
// config can never disagree.
#ifndef QWR_CORE_PARAMS_H_
#define QWR_CORE_PARAMS_H_

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/error.h"
#include "core/strings.h"

namespace qwr::core {

// Ordered key=value assignments (presets, sweep overrides, --set flags).
using Overrides = std::vector<std::pair<std::string, std::string>>;

// "key=value" → {key, value}; UsageError on a missing '=' or empty key.
std::pair<std::string, std::string> ParseAssignment(std::string_view text);

// Value parsers shared by the spec; each throws UsageError naming `key` and the valid range.
int ParseIntValue(std::string_view key, std::string_view text, int lo, int hi);
double ParseDoubleValue(std::string_view key, std::string_view text, double lo, double hi);
bool ParseBoolValue(std::string_view key, std::string_view text);
std::vector<int> ParseIntListValue(std::string_view key, std::string_view text, int lo, int hi);
// The shortest text that parses back to the same double.
std::string FormatDouble(double v);

// What `qwr algos NAME` prints for one parameter.
struct ParamInfo {
  std::string name;
  std::string type;           // int, double, bool, string, enum, int-list
  std::string default_value;  // as text
  std::string range;          // "[lo, hi]" or "a|b|c" or ""
  std::string doc;
};

// The prefix of an environment option's line in a run's canonical settings text
// ("env.time_limit=50"): the options an env is built with (envs/registry.h) live beside the
// algorithm's settings, appear only when not at their defaults, and are never the agent's.
inline constexpr std::string_view kEnvOptionPrefix = "env.";

// The preset every algorithm has besides its own (algorithms/registry.h): no values, every
// parameter at its declared default. A sweep entry without a preset (or with "") names it.
inline constexpr std::string_view kDefaultsPreset = "defaults";

// A named set of overrides, optionally with extra values per environment or suite.
struct Preset {
  std::string name;
  std::string doc;
  Overrides values;
  // env name or suite name ("mujoco", "minatar", "toy") -> overrides applied after `values`;
  // the suite's come first, then the env's
  std::map<std::string, Overrides> per_env;
  int64_t budget_steps = 100000;  // the preset's default budget (never part of the run id)

  // `values`, then the suite's, then the env's overrides
  Overrides For(const std::string& env, const std::string& suite) const {
    Overrides out = values;
    for (const std::string& key : {suite, env}) {
      if (auto it = per_env.find(key); it != per_env.end()) {
        out.insert(out.end(), it->second.begin(), it->second.end());
      }
    }
    return out;
  }
};

template <typename S>
class ParamSpec {
 public:
  explicit ParamSpec(std::string owner) : owner_(std::move(owner)) {}
  // a table whose defaults are `defaults` rather than a default-constructed S (an environment's
  // options, whose defaults differ from one environment to the next)
  ParamSpec(std::string owner, S defaults)
      : owner_(std::move(owner)), defaults_(std::move(defaults)) {}

  ParamSpec& Int(std::string name, int S::*field, int lo, int hi, std::string doc) {
    const std::string range = "[" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
    return Add(
        std::move(name), "int", range, std::move(doc),
        [=](S& s, std::string_view key, std::string_view v) {
          s.*field = ParseIntValue(key, v, lo, hi);
        },
        [=](const S& s) { return std::to_string(s.*field); });
  }
  ParamSpec& Double(std::string name, double S::*field, double lo, double hi, std::string doc) {
    const std::string range = "[" + FormatDouble(lo) + ", " + FormatDouble(hi) + "]";
    return Add(
        std::move(name), "double", range, std::move(doc),
        [=](S& s, std::string_view key, std::string_view v) {
          s.*field = ParseDoubleValue(key, v, lo, hi);
        },
        [=](const S& s) { return FormatDouble(s.*field); });
  }
  ParamSpec& Bool(std::string name, bool S::*field, std::string doc) {
    return Add(
        std::move(name), "bool", "true|false", std::move(doc),
        [=](S& s, std::string_view key, std::string_view v) { s.*field = ParseBoolValue(key, v); },
        [=](const S& s) { return std::string(s.*field ? "true" : "false"); });
  }
  ParamSpec& IntList(std::string name, std::vector<int> S::*field, int lo, int hi,
                     std::string doc) {
    const std::string range =
        "comma-separated, each in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
    return Add(
        std::move(name), "int-list", range, std::move(doc),
        [=](S& s, std::string_view key, std::string_view v) {
          s.*field = ParseIntListValue(key, v, lo, hi);
        },
        [=](const S& s) {
          std::string out;
          for (size_t i = 0; i < (s.*field).size(); ++i) {
            if (i) out += ",";
            out += std::to_string((s.*field)[i]);
          }
          return out;
        });
  }
  template <typename E>
  ParamSpec& Enum(std::string name, E S::*field, std::vector<std::pair<std::string, E>> choices,
                  std::string doc) {
    std::vector<std::string> names;
    for (const auto& c : choices) names.push_back(c.first);
    const std::string range = Join(names, "|");
    return Add(
        std::move(name), "enum", range, std::move(doc),
        [=](S& s, std::string_view key, std::string_view v) {
          for (const auto& c : choices) {
            if (c.first == v) {
              s.*field = c.second;
              return;
            }
          }
          throw UsageError("parameter '" + std::string(key) + "': '" + std::string(v) +
                           "' is not one of " + range + " (did you mean '" + Nearest(v, names) +
                           "'?)");
        },
        [=](const S& s) {
          for (const auto& c : choices) {
            if (c.second == s.*field) return c.first;
          }
          return std::string("?");
        });
  }

  // Sets one parameter from text; UsageError for unknown keys (naming the nearest) and bad values.
  void Set(S& s, std::string_view key, std::string_view value) const {
    Find(key).set(s, key, value);
  }
  void Apply(S& s, const Overrides& overrides) const {
    for (const auto& [k, v] : overrides) Set(s, k, v);
  }
  std::string Get(const S& s, std::string_view key) const { return Find(key).get(s); }
  bool Has(std::string_view key) const {
    for (const auto& e : entries_) {
      if (e.info.name == key) return true;
    }
    return false;
  }
  // Every parameter's value in declaration order.
  Overrides Values(const S& s) const {
    Overrides out;
    for (const auto& e : entries_) out.emplace_back(e.info.name, e.get(s));
    return out;
  }
  // One "key=value" line per parameter: the canonical text hashed into run ids and stored.
  // Parameters marked OmitDefault() appear only when they differ from their default, so that
  // declaring a new parameter leaves every existing run id what it was.
  std::string Canonical(const S& s) const {
    std::string out;
    for (const auto& e : entries_) {
      const std::string v = e.get(s);
      if (e.omit_default && v == e.get(defaults_)) continue;
      out += e.info.name + "=" + v + "\n";
    }
    return out;
  }
  // Marks the parameter declared last: its default value is left out of Canonical().
  ParamSpec& OmitDefault() {
    entries_.back().omit_default = true;
    return *this;
  }
  // The declared table with its defaults (a default-constructed S unless given).
  std::vector<ParamInfo> Describe() const {
    std::vector<ParamInfo> out;
    for (const auto& e : entries_) {
      ParamInfo info = e.info;
      info.default_value = e.get(defaults_);
      out.push_back(std::move(info));
    }
    return out;
  }
  std::vector<std::string> Names() const {
    std::vector<std::string> out;
    for (const auto& e : entries_) out.push_back(e.info.name);
    return out;
  }
  const std::string& owner() const { return owner_; }
  const S& defaults() const { return defaults_; }

 private:
  struct Entry {
    ParamInfo info;
    std::function<void(S&, std::string_view, std::string_view)> set;
    std::function<std::string(const S&)> get;
    bool omit_default = false;
  };

  ParamSpec& Add(std::string name, std::string type, std::string range, std::string doc,
                 std::function<void(S&, std::string_view, std::string_view)> set,
                 std::function<std::string(const S&)> get) {
    entries_.push_back({{std::move(name), std::move(type), "", std::move(range), std::move(doc)},
                        std::move(set),
                        std::move(get)});
    return *this;
  }
  const Entry& Find(std::string_view key) const {
    for (const auto& e : entries_) {
      if (e.info.name == key) return e;
    }
    ThrowUnknown("parameter of " + owner_, key, Names());
  }

  std::string owner_;
  S defaults_{};
  std::vector<Entry> entries_;
};

}  // namespace qwr::core

#endif  // QWR_CORE_PARAMS_H_
