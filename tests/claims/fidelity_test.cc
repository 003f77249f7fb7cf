// Pins every behaviour taken from the reference implementations in the fidelity review:
// trax at c0beb392 (actor_critic.py, advantages.py, task.py, models/rl.py, light_mujoco.gin)
// and xbpeng/awr (rl_agent.py, awr_agent.py, util/normalizer.py, util/replay_buffer.py).
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <memory>
#include <string>
#include <tuple>
#include <vector>

#include "algorithms/actor.h"
#include "algorithms/loop_settings.h"
#include "common.h"
#include "core/hash.h"
#include "envs/minatar/freeway.h"

namespace qwr::testing {
namespace {

using algorithms::ActMode;
using algorithms::Matf;

// A one-dimensional env in [-1, 1] that records every action it is given; episodes last
// `time_limit` steps (truncated) unless the observation passes 3 (terminated).
class RecordingEnv : public envs::Env {
 public:
  explicit RecordingEnv(int time_limit, std::vector<double>* received)
      : Env(envs::EnvSpec{
            "Recording", "toy", {1}, core::ActionSpace::Box({-1.0}, {1.0}), time_limit}),
        received_(received) {}

 private:
  void ResetImpl(uint64_t) override { obs_[0] = 0; }
  std::pair<double, bool> StepImpl(std::span<const double> action) override {
    received_->push_back(action[0]);
    obs_[0] += 0.5;
    return {1.0, obs_[0] > 3.0};
  }
  void SaveImpl(core::Writer& out) const override { out.F64(obs_[0]); }
  void LoadImpl(core::Reader& in) override { obs_[0] = in.F64(); }
  std::vector<double>* received_;
};

// Always acts 5.0 (outside the box), records μ = 0, never trains; schedule of 4 steps.
class FixedAgent : public algorithms::Agent {
 public:
  int dist_param_size() const override { return 1; }
  algorithms::DataSchedule schedule() const override { return {4, {}}; }
  void Act(std::span<const double>, ActMode, std::span<double> action,
           std::span<float> dist) override {
    action[0] = 5.0;
    dist[0] = 0;
  }
  algorithms::IterationStats Train(algorithms::replay::ReplayBuffer& buffer, int) override {
    seen_steps.push_back(buffer.num_steps());
    return {};
  }
  void Save(core::Writer&) const override {}
  void Load(core::Reader&) override {}
  uint64_t ParameterHash() const override { return 0; }
  bool ParametersFinite() const override { return true; }
  std::vector<int64_t> seen_steps;
};

struct Recorded {
  std::vector<double> train, eval;
  std::unique_ptr<harness::Experiment> experiment;
  FixedAgent* agent = nullptr;
};

Recorded MakeRecorded(const algorithms::LoopSettings& loop, int time_limit = 6) {
  Recorded r;
  auto agent = std::make_unique<FixedAgent>();
  r.agent = agent.get();
  harness::ExperimentOptions options;
  options.budget_steps = 1000;
  options.eval_episodes = 1;
  options.loop = loop;
  r.experiment = std::make_unique<harness::Experiment>(
      std::make_unique<RecordingEnv>(time_limit, &r.train),
      std::make_unique<RecordingEnv>(time_limit, &r.eval), std::move(agent), options);
  return r;
}

TEST_CASE("The env receives the raw sampled action by default, as trax and xbpeng pass it") {
  // trax training.py:376 / task.py:232 and xbpeng rl_agent.py:321-341 step the env with the
  // Gaussian sample; Gym charges its control cost on it and MuJoCo clamps ctrl itself
  Recorded raw = MakeRecorded({});
  raw.experiment->RunIteration();
  REQUIRE(!raw.train.empty());
  for (double a : raw.train) CHECK(a == 5.0);
  for (double a : raw.eval) CHECK(a == 5.0);
  CHECK(raw.experiment->buffer().action(0)[0] == 5.0f);

  algorithms::LoopSettings clip;
  clip.clip_actions = true;
  Recorded clipped = MakeRecorded(clip);
  clipped.experiment->RunIteration();
  for (double a : clipped.train) CHECK(a == 1.0);
  for (double a : clipped.eval) CHECK(a == 1.0);
  // the buffer keeps the action as sampled either way
  CHECK(clipped.experiment->buffer().action(0)[0] == 5.0f);
}

TEST_CASE("A truncation is stored as a terminal without a final row only when asked (trax)") {
  for (const bool as_terminal : {false, true}) {
    INFO("truncation_as_terminal " << as_terminal);
    algorithms::LoopSettings loop;
    loop.truncation_as_terminal = as_terminal;
    // 3 steps per episode: truncated before the observation passes 3
    Recorded r = MakeRecorded(loop, /*time_limit=*/3);
    const harness::IterationResult it = r.experiment->RunIteration();
    const auto& buffer = r.experiment->buffer();
    // 4 steps: one whole episode (3 steps, truncated) and one step of the next
    REQUIRE(buffer.num_steps() == 4);
    CHECK(buffer.size() == (as_terminal ? 4 : 5));
    CHECK(buffer.terminated(2) == as_terminal);
    CHECK(buffer.truncated(2) == !as_terminal);
    // the episode record still says how it ended
    REQUIRE(it.episodes.size() == 1);
    CHECK(it.episodes[0].truncated);
  }
}

TEST_CASE("Whole-episode collection plays episodes until at least N steps (trax, xbpeng)") {
  // trax task.py:487-493 and xbpeng rl_agent.py:276-289: whole episodes, at least N steps
  algorithms::LoopSettings loop;
  loop.collect = algorithms::Collect::kEpisodes;
  Recorded r = MakeRecorded(loop, /*time_limit=*/3);
  const harness::IterationResult first = r.experiment->RunIteration();
  // N = 4 with 3-step episodes: two episodes, 6 steps
  CHECK(first.env_steps == 6);
  CHECK(first.episodes.size() == 2);
  const harness::IterationResult second = r.experiment->RunIteration();
  CHECK(second.env_steps == 12);
  bool found = false;
  for (const auto& [key, value] : second.stats) {
    if (key == "collected_steps") found = value == 6.0;
  }
  CHECK(found);
  // steps mode collects exactly N and carries the open episode over
  Recorded steps = MakeRecorded({}, /*time_limit=*/3);
  CHECK(steps.experiment->RunIteration().env_steps == 4);
  CHECK(steps.experiment->RunIteration().env_steps == 8);
}

TEST_CASE("Every iteration records how many episodes the time limit truncated") {
  Recorded r = MakeRecorded({}, /*time_limit=*/3);
  const harness::IterationResult it = r.experiment->RunIteration();
  double truncated = -1, ended = -1;
  for (const auto& [key, value] : it.stats) {
    if (key == "episodes_truncated") truncated = value;
    if (key == "episodes_ended") ended = value;
  }
  CHECK(truncated == 1);
  CHECK(ended == 1);
}

TEST_CASE("Training sees at most the replay capacity: eviction comes before Train") {
  // QWR with n_replay_epochs = 2 and AWR with a 1500-step FIFO, 1000 steps per iteration: the
  // buffer Train sees holds 1000, 2000, 2000 (QWR) and 1000, 1500, 1500 (AWR) steps
  for (const auto& [algo, capacity_key, capacity, expected] :
       std::vector<std::tuple<std::string, std::string, std::string, std::vector<double>>>{
           {"qwr", "n_replay_epochs", "2", {1000, 2000, 2000}},
           {"awr", "replay_steps", "1500", {1000, 1500, 1500}}}) {
    INFO(algo);
    const std::string critic = algo == "qwr" ? "n_critic_steps" : "critic_steps";
    const std::string actor = algo == "qwr" ? "n_actor_steps" : "actor_steps";
    auto e = MakeExperiment(algo, "PointMass",
                            {{capacity_key, capacity},
                             {"steps_per_iteration", "1000"},
                             {critic, "1"},
                             {actor, "1"},
                             {"hidden", "8"}},
                            /*seed=*/0, /*budget=*/3000, /*eval_episodes=*/1);
    for (double want : expected) {
      const harness::IterationResult it = e->RunIteration();
      double seen = -1;
      for (const auto& [key, value] : it.stats) {
        if (key == "replay_steps") seen = value;
      }
      CHECK(seen == want);
    }
  }
}

// Humanoid observations of `iterations` × 1000 steps of the clipped N(0, 0.4) policy, run
// through the normalizer as an agent does: each iteration is normalized by the statistics of
// the earlier ones (that is what the policy saw while collecting it), then fed to them.
struct NormalizedRollout {
  double abs_max = 0;
  double clipped_fraction = 0;
};

NormalizedRollout RollHumanoid(const algorithms::ObsNormSettings& settings, int iterations) {
  auto env = envs::MakeEnv("Humanoid");
  const core::Spaces spaces = env->spec().spaces();
  algorithms::replay::ReplayBuffer buffer(spaces.obs_size(), spaces.action.size(), 1,
                                          {algorithms::replay::Capacity::Kind::kIterations, 50});
  algorithms::ObsNormalizer normalizer(spaces, settings);
  core::Rng rng(/*seed=*/1);
  std::vector<double> action(spaces.action.size());
  const float mu[1] = {0};
  Matf x(spaces.obs_size(), 1);
  NormalizedRollout out;
  int64_t values = 0, clipped = 0;
  env->Reset(rng.NextU64());
  for (int it = 0; it < iterations; ++it) {
    for (int t = 0; t < 1000; ++t) {
      const std::vector<double> obs(env->obs().begin(), env->obs().end());
      if (it > 0) {
        normalizer.One(obs, x);
        out.abs_max = std::max(out.abs_max, double(x.cwiseAbs().maxCoeff()));
      }
      for (size_t d = 0; d < action.size(); ++d) {
        action[d] = std::clamp(0.4 * rng.Normal(), spaces.action.low[d], spaces.action.high[d]);
      }
      const envs::StepResult step = env->Step(action);
      buffer.AddStep(obs, mu, action, step.reward, step.terminated, step.truncated);
      if (step.terminated || step.truncated) env->Reset(rng.NextU64());
    }
    std::vector<int64_t> rows;
    for (int64_t r = buffer.first_row_of_iteration(); r < buffer.size(); ++r) rows.push_back(r);
    if (it > 0) {
      Matf batch(spaces.obs_size(), rows.size());
      normalizer.Batch(buffer, rows, batch);
      for (int i = 0; i < batch.size(); ++i) {
        clipped += settings.clip > 0 && std::abs(batch(i)) >= float(settings.clip);
      }
      values += batch.size();
    }
    normalizer.Update(buffer);
    buffer.EndIteration();
  }
  out.clipped_fraction = values ? double(clipped) / double(values) : 0.0;
  return out;
}

TEST_CASE("Without a std floor and a clip, Humanoid's normalized inputs explode past 1e4") {
  // Gym v4's cfrc_ext is real (all zeros under mujoco-py's v2): dimensions that are constant in
  // the first iteration get std 0, and (x - mean) / (0 + 1e-5) scales their later values 1e5×
  algorithms::ObsNormSettings settings;
  settings.mode = algorithms::ObsNorm::kRunning;
  settings.std_floor = 0;
  settings.clip = 0;
  CHECK(RollHumanoid(settings, /*iterations=*/4).abs_max > 1e4);
}

TEST_CASE("With xbpeng's std floor and the clip at 10, at most 1 % of Humanoid's inputs clip") {
  const NormalizedRollout r = RollHumanoid(algorithms::ObsNormSettings{}, /*iterations=*/4);
  CHECK(r.abs_max <= 10.0);
  CHECK(r.clipped_fraction <= 0.01);
}

TEST_CASE("A QWR run on Humanoid records the normalizer's statistics in every iteration") {
  auto e = MakeExperiment("qwr", "Humanoid",
                          {{"n_critic_steps", "2"}, {"n_actor_steps", "2"}, {"hidden", "16"}},
                          /*seed=*/0, /*budget=*/3000, /*eval_episodes=*/1);
  for (int it = 0; it < 3; ++it) {
    const harness::IterationResult r = e->RunIteration();
    double abs_max = -1, clipped = -1;
    for (const auto& [key, value] : r.stats) {
      if (key == "obs_norm_abs_max") abs_max = value;
      if (key == "obs_clipped_fraction") clipped = value;
    }
    INFO("iteration " << it);
    CHECK(abs_max > 0);
    CHECK(clipped >= 0);
    CHECK(clipped <= 0.01);
  }
}

TEST_CASE("MinAtar frames reach every algorithm's networks raw: no normalizer in any preset") {
  // trax's Atari config has no normalizer and MinAtar's networks read the 0/1 frames
  const core::Spaces frames = envs::MakeEnv("Breakout")->spec().spaces();
  algorithms::ObsNormalizer normalizer(frames, algorithms::ObsNormSettings{});
  CHECK(normalizer.identity());
  for (const std::string& algo : algorithms::AlgoNames()) {
    for (const core::Preset& preset : algorithms::DescribeAlgo(algo).presets) {
      INFO(algo << " " << preset.name);
      const auto config = algorithms::Resolve(algo, preset.name, "Breakout", "minatar", {});
      CHECK(config.settings.find("obs_normalizer=running") == std::string::npos);
    }
  }
  // a vector observation gets the running normalizer
  CHECK_FALSE(algorithms::ObsNormalizer(envs::MakeEnv("Hopper")->spec().spaces(),
                                        algorithms::ObsNormSettings{})
                  .identity());
}

TEST_CASE("AWR peng samples Humanoid actions with std 0.4 in box units: 0.16 raw (xbpeng)") {
  // xbpeng rl_agent.py:214-228 normalizes actions by the box's half-range (0.4 on Humanoid)
  auto env = envs::MakeEnv("Humanoid");
  const auto config = algorithms::Resolve("awr", "peng", "Humanoid", "mujoco", {});
  auto agent = algorithms::MakeAgent(config, env->spec().spaces(), /*seed=*/3);
  const std::vector<double> obs(env->Reset(1).begin(), env->Reset(1).end());
  std::vector<double> action(env->spec().action.size()), mode(action.size());
  std::vector<float> dist(agent->dist_param_size());
  agent->Act(obs, ActMode::kDeterministic, mode, dist);
  double sq = 0;
  int64_t count = 0;
  for (int i = 0; i < 4000; ++i) {
    agent->Act(obs, ActMode::kExplore, action, dist);
    for (size_t d = 0; d < action.size(); ++d) sq += (action[d] - mode[d]) * (action[d] - mode[d]);
    count += static_cast<int64_t>(action.size());
  }
  // 68,000 draws: the std estimate's relative error is about 1/sqrt(2n) = 0.3 %
  CHECK(std::sqrt(sq / double(count)) == Approx(0.16).epsilon(0.01));
}

TEST_CASE("The presets follow their references' settings") {
  // trax light_mujoco.gin, AWR with q_value = False (margin 3 and a sync every 100 critic steps
  // are the parameters' defaults, so they are not in the text)
  const std::string trax = algorithms::Resolve("awr", "trax", "Hopper", "mujoco", {}).settings;
  for (const char* line : {"variant=trax\n", "replay_iterations=50\n", "action_bound_penalty=0\n",
                           "critic_steps=3000\n", "hidden=256,256\n", "policy_std=0.4\n"}) {
    CHECK(trax.find(line) != std::string::npos);
  }
  // xbpeng's data handling in `peng`, and only there
  const std::string peng = algorithms::Resolve("awr", "peng", "Hopper", "mujoco", {}).settings;
  CHECK(peng.find("normalize_actions=true\n") != std::string::npos);
  CHECK(peng.find("shuffled_epochs=true\n") != std::string::npos);
  const std::string matched =
      algorithms::Resolve("awr", "matched", "Hopper", "mujoco", {}).settings;
  CHECK(matched.find("normalize_actions") == std::string::npos);
  // trax's value head U(±1e-6) (light_mujoco.gin:48) and QWR's absent bound penalty in trax,
  // matched and its test-budget twin quick; peng keeps xbpeng's Glorot head (awr_agent.py:207)
  // and penalty 10 (awr_agent.py:70)
  for (const char* preset : {"trax", "matched", "quick"}) {
    INFO(preset);
    const std::string text = algorithms::Resolve("awr", preset, "Hopper", "mujoco", {}).settings;
    CHECK(text.find("value_head_init=1e-06\n") != std::string::npos);
    CHECK(text.find("action_bound_penalty=0\n") != std::string::npos);
  }
  CHECK(peng.find("value_head_init") == std::string::npos);
  CHECK(peng.find("action_bound_penalty=10\n") != std::string::npos);
  // trax's action injection on MinAtar is 256 wide (inject_actions_dim)
  const std::string minatar =
      algorithms::Resolve("qwr", "paper", "Breakout", "minatar", {}).settings;
  CHECK(minatar.find("inject_width=256\n") != std::string::npos);
}

TEST_CASE("Every algorithm has a defaults preset: its declared defaults, on every suite") {
  for (const std::string& algo : algorithms::AlgoNames()) {
    INFO(algo);
    const auto presets = algorithms::DescribeAlgo(algo).presets;
    REQUIRE_FALSE(presets.empty());
    CHECK(presets.back().name == core::kDefaultsPreset);
    CHECK(presets.back().values.empty());
    CHECK(presets.back().per_env.empty());
    CHECK_NOTHROW(algorithms::Resolve(algo, "defaults", "Hopper", "mujoco", {}));
  }
  // AWR's defaults are xbpeng's default column (settings.h), not any preset's values
  const std::string awr = algorithms::Resolve("awr", "defaults", "Hopper", "mujoco", {}).settings;
  for (const char* line : {"steps_per_iteration=2048\n", "critic_lr=0.01\n", "optimizer=sgd\n",
                           "action_bound_penalty=10\n"}) {
    CHECK(awr.find(line) != std::string::npos);
  }
  // QWR's defaults on MinAtar are not `paper` there (no MinAtar overrides)
  CHECK(algorithms::Resolve("qwr", "defaults", "Breakout", "minatar", {}).settings !=
        algorithms::Resolve("qwr", "paper", "Breakout", "minatar", {}).settings);
  // an unknown preset lists it among the valid ones
  try {
    algorithms::Resolve("awr", "paper", "Hopper", "mujoco", {});
    FAIL("awr has no paper preset");
  } catch (const core::UsageError& e) {
    CHECK_THAT(e.what(), Catch::Contains("defaults"));
  }
}

TEST_CASE("Every preset's run ids are pinned") {
  // seed 0; a new parameter must leave these as they are (OmitDefault), and a preset change that
  // moves one updates it here on purpose. AWR trax, matched and quick moved with issue 22's value
  // head and bound penalty (from 9e682595b2d1c9f1, e0f1fd1aee309ee2, 3dcc307bd330378a on Hopper).
  const std::vector<std::tuple<std::string, std::string, std::string, std::string>> pinned = {
      {"qwr", "paper", "Hopper", "5b325ce8844985e5"},
      {"qwr", "paper", "Breakout", "356414a6229ca650"},
      {"qwr", "quick", "Hopper", "3b31aaacbd51ad16"},
      {"qwr", "quick", "Breakout", "a94524aa71143e26"},
      {"qwr", "quick", "ChainContinuous", "22b8c1a269d5ab4a"},
      {"awr", "peng", "Hopper", "479b5f5c7bab0cb8"},
      {"awr", "peng", "Breakout", "45a17aba171e23a4"},
      {"awr", "trax", "Hopper", "e28ec2252effae39"},
      {"awr", "trax", "Breakout", "f88e6cf646e9283b"},
      {"awr", "matched", "Hopper", "f2daf395dab5603e"},
      {"awr", "matched", "Breakout", "42c151b74e468f42"},
      {"awr", "quick", "Hopper", "708137e8d6bafae8"},
      {"awr", "quick", "Breakout", "f4abb95f5855d4f4"},
      {"awr", "quick", "ChainContinuous", "9e52cc299aedca38"},
      {"random", "paper", "Hopper", "47fe970da52133fe"},
      {"random", "paper", "Breakout", "3fbc1a6e1444d088"},
      {"sac", "cleanrl", "Hopper", "c8dea14d5ee12c56"},
      {"sac", "quick", "Hopper", "f581e83866474e49"},
      {"ppo", "cleanrl", "Hopper", "bd93b79b8f269fa7"},
      {"ppo", "quick", "Hopper", "9a6ca6843a563670"},
  };
  for (const auto& [algo, preset, env, run_id] : pinned) {
    INFO(algo << " " << preset << " " << env);
    const std::string suite = envs::MakeEnv(env)->spec().suite;
    const auto config = algorithms::Resolve(algo, preset, env, suite, {});
    CHECK(core::RunId(algo, config.settings, env, 0) == run_id);
  }
}

TEST_CASE("New parameters at their defaults leave the canonical settings and run ids as before") {
  // the canonical text of QWR's paper preset on Hopper as the code before the fidelity review
  // wrote it: every parameter added since is OmitDefault() and absent at its default
  const std::string settings = algorithms::Resolve("qwr", "paper", "Hopper", "mujoco", {}).settings;
  for (const char* key : {"obs_normalizer", "obs_clip", "obs_std_floor", "normalize_actions",
                          "inject_width", "clip_actions", "collect", "truncation_as_terminal"}) {
    CHECK(settings.find(std::string(key) + "=") == std::string::npos);
  }
  CHECK(core::RunId("qwr", settings, "Hopper", 0) ==
        core::RunId("qwr",
                    algorithms::Resolve("qwr", "paper", "Hopper", "mujoco",
                                        {{"clip_actions", "false"}, {"obs_clip", "10"}})
                        .settings,
                    "Hopper", 0));
  // a non-default loop value enters the settings text
  CHECK(algorithms::Resolve("qwr", "paper", "Hopper", "mujoco", {{"clip_actions", "true"}})
            .settings.find("clip_actions=true\n") != std::string::npos);
}

}  // namespace
}  // namespace qwr::testing
