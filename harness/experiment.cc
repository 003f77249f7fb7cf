#include "harness/experiment.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "core/interrupt.h"
#include "envs/registry.h"

namespace qwr::harness {
namespace {

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

}  // namespace

Experiment::Experiment(std::unique_ptr<envs::Env> env, std::unique_ptr<envs::Env> eval_env,
                       std::unique_ptr<algorithms::Agent> agent, ExperimentOptions options)
    : env_(std::move(env)),
      eval_env_(std::move(eval_env)),
      agent_(std::move(agent)),
      options_(options),
      buffer_(env_->spec().spaces().obs_size(), env_->spec().action.size(),
              agent_->dist_param_size(), agent_->schedule().capacity),
      env_rng_(core::Rng::Derive(options.seed, "env")) {
  action_.resize(env_->spec().action.size());
  clipped_.resize(action_.size());
  dist_.resize(agent_->dist_param_size());
}

void Experiment::StartEpisode() {
  env_->Reset(env_rng_.NextU64());
  episode_open_ = true;
  episode_return_ = 0;
  episode_length_ = 0;
}

std::span<const double> Experiment::EnvAction(const core::ActionSpace& space,
                                              std::span<const double> action,
                                              std::vector<double>& clipped) const {
  if (space.discrete() || !options_.loop.clip_actions) return action;
  for (size_t d = 0; d < action.size(); ++d) {
    clipped[d] = std::clamp(action[d], space.low[d], space.high[d]);
  }
  return clipped;
}

void Experiment::Collect(int steps, IterationResult& result) {
  const core::ActionSpace& space = env_->spec().action;
  const bool whole_episodes = options_.loop.collect == algorithms::Collect::kEpisodes;
  // kSteps: exactly `steps`; kEpisodes: whole episodes until at least `steps` (an episode
  // left open by an earlier kSteps collection is finished first)
  for (int i = 0; i < steps || (whole_episodes && episode_open_); ++i) {
    core::ThrowIfStopRequested();
    if (!episode_open_) StartEpisode();
    const std::span<const double> obs = env_->obs();
    agent_->Act(obs, algorithms::ActMode::kExplore, action_, dist_);
    scratch_obs_.assign(obs.begin(), obs.end());
    // the env overwrites its observation when stepping; the buffer needs the one acted on.
    // The buffer stores the action as sampled, whatever the env receives.
    const envs::StepResult step = env_->Step(EnvAction(space, action_, clipped_));
    ++env_steps_;
    episode_return_ += step.reward;
    ++episode_length_;
    // trax masks a truncation like a termination (no bootstrap); ours bootstraps it
    const bool as_terminal = step.truncated && options_.loop.truncation_as_terminal;
    buffer_.AddStep(scratch_obs_, dist_, action_, step.reward, step.terminated || as_terminal,
                    step.truncated && !as_terminal);
    if (step.terminated || step.truncated) {
      if (step.truncated && !as_terminal) {
        // V(s_last) needs μ at the final observation; the deterministic mode consumes no
        // randomness
        agent_->Act(step.obs, algorithms::ActMode::kDeterministic, action_, dist_);
        buffer_.AddFinal(step.obs, dist_);
      }
      result.episodes.push_back({episodes_done_++, env_steps_, episode_return_, episode_length_,
                                 iteration_ + 1, step.truncated});
      episode_open_ = false;
    }
    TrainOnCadence(result);
  }
  if (episode_open_) buffer_.SetOpenTail(env_->obs());
}

void Experiment::TrainOnCadence(IterationResult& result) {
  const int every = agent_->schedule().train_every;
  if (every <= 0 || env_steps_ % every != 0) return;
  const auto t0 = std::chrono::steady_clock::now();
  if (episode_open_) buffer_.SetOpenTail(env_->obs());
  agent_->TrainStep(buffer_, env_steps_);
  result.train_seconds += Seconds(t0);
}

std::pair<double, int64_t> Experiment::EvalEpisode(int e, const EvalStepFn& on_step) {
  std::vector<double> action(action_.size());
  std::vector<float> dist(dist_.size());
  std::vector<double> clipped(action_.size());
  const core::ActionSpace& space = eval_env_->spec().action;
  // evaluation passes actions to the env as collection does (clipped or raw)
  // the same evaluation starts after every iteration: episode e of stream "eval/e"
  const uint64_t seed = core::Rng::Derive(options_.seed, "eval/" + std::to_string(e)).NextU64();
  std::span<const double> obs = eval_env_->Reset(seed);
  double ret = 0;
  int64_t length = 0;
  if (on_step) on_step(*eval_env_, 0, ret, false);
  while (true) {
    agent_->Act(obs, algorithms::ActMode::kDeterministic, action, dist);
    const envs::StepResult step = eval_env_->Step(EnvAction(space, action, clipped));
    ret += step.reward;
    ++length;
    obs = step.obs;
    const bool done = step.terminated || step.truncated;
    if (on_step) on_step(*eval_env_, static_cast<int>(length), ret, done);
    if (done) break;
  }
  return {ret, length};
}

double Experiment::PlayEvalEpisode(int e, const EvalStepFn& on_step) {
  return EvalEpisode(e, on_step).first;
}

EvalResult Experiment::Evaluate(int episodes) {
  EvalResult out;
  std::vector<double> returns;
  int64_t total_length = 0;
  for (int e = 0; e < episodes; ++e) {
    core::ThrowIfStopRequested();
    const auto [ret, length] = EvalEpisode(e, {});
    returns.push_back(ret);
    total_length += length;
  }
  double sum = 0, sq = 0;
  for (double r : returns) sum += r;
  out.episodes = static_cast<int>(returns.size());
  out.mean_return = out.episodes ? sum / out.episodes : 0.0;
  out.mean_length = out.episodes ? static_cast<double>(total_length) / out.episodes : 0.0;
  for (double r : returns) sq += (r - out.mean_return) * (r - out.mean_return);
  // population std over the evaluation episodes
  out.std_return = out.episodes ? std::sqrt(sq / out.episodes) : 0.0;
  return out;
}

double ParameterHashStat(uint64_t hash) { return static_cast<double>(hash >> 12); }

IterationResult Experiment::RunIteration() {
  if (Done()) throw std::logic_error("Experiment: budget already reached");
  IterationResult result;
  result.iteration = iteration_;
  const int steps = static_cast<int>(std::min<int64_t>(agent_->schedule().steps_per_iteration,
                                                       options_.budget_steps - env_steps_));
  auto t0 = std::chrono::steady_clock::now();
  const int64_t steps_before = env_steps_;
  Collect(steps, result);
  // training sees at most the capacity: evict before Train (trax actor_critic.py:188-195
  // trains on the last n_replay_epochs epochs; xbpeng frees space before storing)
  buffer_.EvictToCapacity();
  // training on the cadence happened inside the collection
  result.collect_seconds = Seconds(t0) - result.train_seconds;

  t0 = std::chrono::steady_clock::now();
  result.stats = agent_->Train(buffer_, iteration_);
  buffer_.EndIteration();
  result.train_seconds += Seconds(t0);

  t0 = std::chrono::steady_clock::now();
  result.eval = Evaluate(options_.eval_episodes);
  result.eval_seconds = Seconds(t0);

  ++iteration_;
  result.env_steps = env_steps_;
  // how many of this iteration's training episodes the time limit (the env's cap) truncated
  int truncated = 0;
  for (const db::EpisodeRecord& e : result.episodes) truncated += e.truncated;
  result.stats.emplace_back("episodes_ended", static_cast<double>(result.episodes.size()));
  result.stats.emplace_back("episodes_truncated", static_cast<double>(truncated));
  result.stats.emplace_back("collected_steps", static_cast<double>(env_steps_ - steps_before));
  // for the report (a policy that stands still is told apart by its episode length) and for
  // `qwr verify` (the parameters after the iteration, bit for bit)
  result.stats.emplace_back("eval/mean_length", result.eval.mean_length);
  result.stats.emplace_back(kParameterHashStat, ParameterHashStat(agent_->ParameterHash()));
  result.stats.emplace_back("time/collect_seconds", result.collect_seconds);
  result.stats.emplace_back("time/train_seconds", result.train_seconds);
  result.stats.emplace_back("time/eval_seconds", result.eval_seconds);
  return result;
}

std::unique_ptr<Experiment> BuildExperiment(const algorithms::AlgoConfig& config, uint64_t seed,
                                            int64_t budget, int eval_episodes) {
  const core::Overrides settings = algorithms::ParseCanonical(config.settings);
  // both instances are built with the options stored in the settings text
  const core::Overrides env_options = envs::EnvOptionsOf(settings);
  auto env = envs::MakeEnv(config.env, env_options);
  auto eval_env = envs::MakeEnv(config.env, env_options);
  auto agent = algorithms::MakeAgent(config, env->spec().spaces(), seed);
  ExperimentOptions options;
  options.seed = seed;
  options.budget_steps = budget;
  options.eval_episodes = eval_episodes;
  options.loop = algorithms::LoopOf(settings);
  return std::make_unique<Experiment>(std::move(env), std::move(eval_env), std::move(agent),
                                      options);
}

void Experiment::Save(core::Writer& out) const {
  out.Tag("experiment");
  out.I64(iteration_);
  out.I64(env_steps_);
  out.I64(episodes_done_);
  out.U8(episode_open_);
  out.F64(episode_return_);
  out.I64(episode_length_);
  env_rng_.Save(out);
  env_->SaveState(out);
  buffer_.Save(out);
  agent_->Save(out);
}

void Experiment::Load(core::Reader& in) {
  in.Tag("experiment");
  iteration_ = static_cast<int>(in.I64());
  env_steps_ = in.I64();
  episodes_done_ = in.I64();
  episode_open_ = in.U8() != 0;
  episode_return_ = in.F64();
  episode_length_ = static_cast<int>(in.I64());
  env_rng_.Load(in);
  env_->LoadState(in);
  buffer_.Load(in);
  agent_->Load(in);
}

}  // namespace qwr::harness
