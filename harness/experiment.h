// The experiment loop shared by every agent: collect the iteration's env steps with the
// exploring policy (recording μ), train, evaluate the deterministic policy on separate
// evaluation episodes. Storage, resume and the CLI sit on top of it (harness/run.h).
#ifndef QWR_HARNESS_EXPERIMENT_H_
#define QWR_HARNESS_EXPERIMENT_H_

#include <cstdint>
#include <functional>
#include <memory>
#include <utility>
#include <vector>

#include "algorithms/agent.h"
#include "algorithms/loop_settings.h"
#include "algorithms/registry.h"
#include "algorithms/replay/replay_buffer.h"
#include "core/rng.h"
#include "db/records.h"
#include "envs/env.h"

namespace qwr::harness {

struct ExperimentOptions {
  uint64_t seed = 0;
  int64_t budget_steps = 100000;  // training env steps; evaluation steps do not count
  int eval_episodes = 10;         // deterministic-policy episodes after every iteration
  algorithms::LoopSettings loop;  // action clipping, collection mode, truncation handling
};

struct EvalResult {
  double mean_return = 0, std_return = 0;
  double mean_length = 0;  // mean episode length (a Hopper that stands still lasts 1000 steps)
  int episodes = 0;
};

// The stored form of Agent::ParameterHash(): its top 52 bits, exact in a double, so that it
// lives among an iteration's statistics (key kParameterHashStat) and `qwr verify` compares it
// bit for bit.
inline constexpr const char* kParameterHashStat = "parameter_hash52";
double ParameterHashStat(uint64_t hash);

struct IterationResult {
  int iteration = 0;      // 0-based index of the iteration just finished
  int64_t env_steps = 0;  // training env steps after it
  EvalResult eval;
  std::vector<db::EpisodeRecord> episodes;  // training episodes that ended in this iteration
  algorithms::IterationStats stats;         // the agent's diagnostics plus time split
  double collect_seconds = 0, train_seconds = 0, eval_seconds = 0;
};

class Experiment {
 public:
  // `env` and `eval_env` are two instances of the same environment.
  Experiment(std::unique_ptr<envs::Env> env, std::unique_ptr<envs::Env> eval_env,
             std::unique_ptr<algorithms::Agent> agent, ExperimentOptions options);

  bool Done() const { return env_steps_ >= options_.budget_steps; }
  // One whole iteration; requires !Done().
  IterationResult RunIteration();
  // The deterministic policy on the fixed evaluation episodes (no state changes).
  EvalResult Evaluate(int episodes);
  // What PlayEvalEpisode shows after the reset and after every step: the evaluation env, the
  // steps taken, the return so far and whether the episode has ended.
  using EvalStepFn = std::function<void(const envs::Env& env, int step, double ret, bool done)>;
  // Episode `e` of Evaluate's fixed evaluation episodes, played the same way, calling `on_step`
  // with the evaluation env after its reset and after every step; returns its return (for
  // videos of the policy: `qwr video`).
  double PlayEvalEpisode(int e, const EvalStepFn& on_step);

  // Exact state: counters, the open episode, every Rng, the agent, the buffer, the env.
  void Save(core::Writer& out) const;
  void Load(core::Reader& in);

  int iteration() const { return iteration_; }
  int64_t env_steps() const { return env_steps_; }
  const algorithms::Agent& agent() const { return *agent_; }
  algorithms::Agent& agent() { return *agent_; }
  const algorithms::replay::ReplayBuffer& buffer() const { return buffer_; }

 private:
  void Collect(int steps, IterationResult& result);
  // the agent's TrainStep when the run's step count reaches its cadence
  void TrainOnCadence(IterationResult& result);
  void StartEpisode();
  // one evaluation episode: {return, length}; `on_step` may be empty
  std::pair<double, int64_t> EvalEpisode(int e, const EvalStepFn& on_step);
  // the action the env receives: the sampled one, or clipped to the box
  std::span<const double> EnvAction(const core::ActionSpace& space, std::span<const double> action,
                                    std::vector<double>& clipped) const;

  std::unique_ptr<envs::Env> env_, eval_env_;
  std::unique_ptr<algorithms::Agent> agent_;
  ExperimentOptions options_;
  algorithms::replay::ReplayBuffer buffer_;
  core::Rng env_rng_;
  int iteration_ = 0;
  int64_t env_steps_ = 0;
  int64_t episodes_done_ = 0;
  bool episode_open_ = false;
  double episode_return_ = 0;
  int episode_length_ = 0;
  // scratch, sized once
  std::vector<double> action_, clipped_, scratch_obs_;
  std::vector<float> dist_;
};

// The experiment of a resolved configuration: two instances of its env (training, evaluation)
// built with the env options of its canonical text, its agent, and the loop settings of it.
std::unique_ptr<Experiment> BuildExperiment(const algorithms::AlgoConfig& config, uint64_t seed,
                                            int64_t budget, int eval_episodes);

}  // namespace qwr::harness

#endif  // QWR_HARNESS_EXPERIMENT_H_
