#include "algorithms/registry.h"

#include <functional>

#include "algorithms/awr/awr_agent.h"
#include "algorithms/loop_settings.h"
#include "algorithms/ppo/ppo_agent.h"
#include "algorithms/qwr/qwr_agent.h"
#include "algorithms/random/random_agent.h"
#include "algorithms/sac/sac_agent.h"
#include "core/strings.h"

namespace qwr::algorithms {
namespace {

// One registered algorithm, its settings type erased.
struct Entry {
  std::string name;
  std::string doc;
  std::function<std::vector<core::ParamInfo>()> describe;
  const std::vector<core::Preset>* presets;
  // canonical settings text of defaults + overrides
  std::function<std::string(const core::Overrides&)> resolve;
  std::function<std::unique_ptr<Agent>(const std::string&, const core::Spaces&, uint64_t)> make;
  bool box_actions = true, discrete_actions = true;
};

// the declared action spaces of an entry
struct Actions {
  bool box = true, discrete = true;
};
constexpr Actions kAnyActions{};
constexpr Actions kBoxOnly{true, false};

template <typename S, typename A>
Entry MakeEntry(std::string name, std::string doc, const core::ParamSpec<S>& spec,
                const std::vector<core::Preset>& presets, Actions actions = kAnyActions) {
  // the loop's keys (loop_settings.h) are not the agent's
  auto parse = [&spec](const core::Overrides& overrides) {
    S s{};
    for (const auto& [k, v] : overrides) {
      if (LoopSpec().Has(k)) continue;
      if (k.starts_with(core::kEnvOptionPrefix)) {
        throw core::UsageError("'" + k +
                               "' is an environment option: set it with --env-set (or a sweep "
                               "entry's env_overrides) without the prefix");
      }
      // an unknown key is told among every key `--set` takes: the agent's and the loop's
      if (!spec.Has(k)) {
        std::vector<std::string> valid = spec.Names();
        for (const std::string& name : LoopSpec().Names()) valid.push_back(name);
        core::ThrowUnknown("parameter of " + spec.owner(), k, valid);
      }
      spec.Set(s, k, v);
    }
    return s;
  };
  return {std::move(name),
          std::move(doc),
          [&spec] { return spec.Describe(); },
          &presets,
          [&spec, parse](const core::Overrides& o) { return spec.Canonical(parse(o)); },
          [parse](const std::string& settings, const core::Spaces& spaces, uint64_t seed) {
            // the environment's options in the settings text are the env's, not the agent's
            core::Overrides agent;
            for (auto& kv : ParseCanonical(settings)) {
              if (!kv.first.starts_with(core::kEnvOptionPrefix)) agent.push_back(std::move(kv));
            }
            return std::unique_ptr<Agent>(std::make_unique<A>(parse(agent), spaces, seed));
          },
          actions.box,
          actions.discrete};
}

const std::vector<Entry>& Entries() {
  // one line per algorithm; the order is the order `qwr algos` prints
  static const std::vector<Entry> entries = {
      MakeEntry<qwr::QwrSettings, qwr::QwrAgent>(
          "qwr", "Q-Value Weighted Regression (Kozakowski et al. 2021), Algorithm 2",
          qwr::QwrSpec(), qwr::QwrPresets()),
      MakeEntry<awr::AwrSettings, awr::AwrAgent>("awr",
                                                 "Advantage-Weighted Regression (Peng et al. 2019)",
                                                 awr::AwrSpec(), awr::AwrPresets()),
      MakeEntry<random::RandomSettings, random::RandomAgent>(
          "random", "uniform random actions (baseline and behaviour policy)", random::RandomSpec(),
          random::RandomPresets()),
      MakeEntry<sac::SacSettings, sac::SacAgent>(
          "sac", "Soft Actor-Critic as CleanRL's sac_continuous_action.py runs it", sac::SacSpec(),
          sac::SacPresets(), kBoxOnly),
      MakeEntry<ppo::PpoSettings, ppo::PpoAgent>(
          "ppo", "Proximal Policy Optimization as CleanRL's ppo_continuous_action.py runs it",
          ppo::PpoSpec(), ppo::PpoPresets(), kBoxOnly),
  };
  return entries;
}

const Entry& Find(const std::string& name) {
  for (const auto& e : Entries()) {
    if (e.name == name) return e;
  }
  core::ThrowUnknown("algorithm", name, AlgoNames());
}

// an entry's presets and, last, the declared defaults that every algorithm has
std::vector<core::Preset> PresetsOf(const Entry& e) {
  std::vector<core::Preset> presets = *e.presets;
  presets.push_back({std::string(core::kDefaultsPreset),
                     "no preset values: every parameter at its declared default (the defaults "
                     "column below); what a sweep entry without a preset runs",
                     {},
                     {},
                     /*budget_steps=*/100000});
  return presets;
}

}  // namespace

std::vector<std::string> AlgoNames() {
  std::vector<std::string> names;
  for (const auto& e : Entries()) names.push_back(e.name);
  return names;
}

AlgoDescription DescribeAlgo(const std::string& name) {
  const Entry& e = Find(name);
  std::vector<core::ParamInfo> params = e.describe();
  for (core::ParamInfo info : LoopSpec().Describe()) {
    info.doc += " [experiment loop]";
    params.push_back(std::move(info));
  }
  return {e.name, e.doc, std::move(params), PresetsOf(e), e.box_actions, e.discrete_actions};
}

AlgoConfig Resolve(const std::string& algo, const std::string& preset, const std::string& env,
                   const std::string& suite, const core::Overrides& overrides) {
  const Entry& e = Find(algo);
  const std::vector<core::Preset> presets = PresetsOf(e);
  const core::Preset* found = nullptr;
  std::vector<std::string> names;
  for (const auto& p : presets) {
    names.push_back(p.name);
    if (p.name == preset) found = &p;
  }
  if (!found) core::ThrowUnknown("preset of " + algo, preset, names);
  core::Overrides all = found->For(env, suite);
  all.insert(all.end(), overrides.begin(), overrides.end());
  // the agent's canonical text, then the loop's non-default values
  LoopSettings loop;
  for (const auto& [k, v] : all) {
    if (LoopSpec().Has(k)) LoopSpec().Set(loop, k, v);
  }
  return {
      algo, preset, env, suite, e.resolve(all) + LoopSpec().Canonical(loop), found->budget_steps};
}

void CheckActionSpace(const std::string& algo, const std::string& env,
                      const core::ActionSpace& action) {
  const Entry& e = Find(algo);
  if (action.discrete() ? !e.discrete_actions : !e.box_actions) {
    throw core::UsageError(
        algo + " is defined for " + (e.discrete_actions ? "discrete" : "continuous (Box)") +
        " actions only; " + (env.empty() ? "this environment" : env) + " has " + action.ToString());
  }
}

std::unique_ptr<Agent> MakeAgent(const AlgoConfig& config, const core::Spaces& spaces,
                                 uint64_t seed) {
  CheckActionSpace(config.algo, config.env, spaces.action);
  return Find(config.algo).make(config.settings, spaces, seed);
}

core::Overrides ParseCanonical(const std::string& settings) {
  core::Overrides out;
  size_t start = 0;
  while (start < settings.size()) {
    size_t end = settings.find('\n', start);
    if (end == std::string::npos) end = settings.size();
    if (end > start) out.push_back(core::ParseAssignment(settings.substr(start, end - start)));
    start = end + 1;
  }
  return out;
}

}  // namespace qwr::algorithms
