// Env step throughput of the MuJoCo environments against the raw simulator.
//
//   BM_EnvStep/<Name>    env.Step() with random actions (Reset at episode ends), steps/s
//   BM_RawMjStep/<Name>  data->ctrl = action and frame_skip x mj_step on the same model, steps/s
//   BM_EnvOverhead/<Name> both, interleaved in blocks of kBlock steps on the same trajectory
//                         segment and timed with the thread's CPU clock, so that a load that
//                         changes during the run affects both alike; counter overhead_pct
//
// Both replay one recorded cycle of kCycle steps: the same actions, and at the same indices a
// reset (the env's Reset(seed); for the raw loop mj_resetData + the recorded reset state +
// mj_forward), so both simulate the identical trajectory and the difference is the env's own
// overhead (observation, reward, termination, mj_rnePostConstraint for Humanoid).
#include <benchmark/benchmark.h>
#include <mujoco/mujoco.h>

#include <ctime>
#include <memory>
#include <string>
#include <vector>

#include "core/rng.h"
#include "envs/mujoco/halfcheetah.h"
#include "envs/mujoco/hopper.h"
#include "envs/mujoco/humanoid.h"
#include "envs/mujoco/walker2d.h"

namespace qwr::envs {
namespace {

constexpr int kCycle = 2000;

// one cycle of actions and episode starts, recorded by running the env once
struct Recording {
  int action_size = 0;
  std::vector<double> actions;     // kCycle x action_size
  std::vector<int> reset_before;   // step index -> index into seeds / states, or -1
  std::vector<uint64_t> seeds;     // Reset seed of each episode start
  std::vector<double> qpos, qvel;  // the state right after each Reset
};

Recording Record(MujocoEnv& env) {
  Recording rec;
  const core::ActionSpace& space = env.spec().action;
  rec.action_size = space.size();
  core::Rng rng(/*seed=*/1);
  const int nq = env.model()->nq, nv = env.model()->nv;
  bool need_reset = true;
  for (int t = 0; t < kCycle; ++t) {
    if (need_reset) {
      const uint64_t seed = rec.seeds.size();
      env.Reset(seed);
      rec.reset_before.push_back(static_cast<int>(rec.seeds.size()));
      rec.seeds.push_back(seed);
      rec.qpos.insert(rec.qpos.end(), env.data()->qpos, env.data()->qpos + nq);
      rec.qvel.insert(rec.qvel.end(), env.data()->qvel, env.data()->qvel + nv);
    } else {
      rec.reset_before.push_back(-1);
    }
    const size_t first = rec.actions.size();
    for (int i = 0; i < rec.action_size; ++i) {
      rec.actions.push_back(rng.Uniform(space.low[i], space.high[i]));
    }
    const StepResult r =
        env.Step(std::span<const double>(rec.actions.data() + first, rec.action_size));
    need_reset = r.terminated || r.truncated;
  }
  return rec;
}

template <typename E>
void BM_EnvStep(benchmark::State& state) {
  E env;
  const Recording rec = Record(env);
  int t = 0;
  for (auto _ : state) {
    if (rec.reset_before[t] >= 0) env.Reset(rec.seeds[rec.reset_before[t]]);
    const StepResult r = env.Step(
        std::span<const double>(rec.actions.data() + t * rec.action_size, rec.action_size));
    benchmark::DoNotOptimize(r.reward);
    if (++t == kCycle) t = 0;
  }
  state.SetItemsProcessed(state.iterations());
}

template <typename E>
void BM_RawMjStep(benchmark::State& state) {
  E env;
  const Recording rec = Record(env);
  const mjModel* m = env.model();
  mjData* d = mj_makeData(m);
  const int frame_skip = env.frame_skip();
  const auto run_step = [&](int t) {
    const int episode = rec.reset_before[t];
    if (episode >= 0) {
      mj_resetData(m, d);
      mju_copy(d->qpos, rec.qpos.data() + episode * m->nq, m->nq);
      mju_copy(d->qvel, rec.qvel.data() + episode * m->nv, m->nv);
      mj_forward(m, d);
    }
    mju_copy(d->ctrl, rec.actions.data() + t * rec.action_size, m->nu);
    for (int i = 0; i < frame_skip; ++i) mj_step(m, d);
  };
  // the raw loop must follow the env's trajectory: replay one cycle against the env's state
  for (int t = 0; t < kCycle; ++t) run_step(t);
  for (int i = 0; i < m->nq; ++i) {
    if (d->qpos[i] != env.data()->qpos[i]) {
      state.SkipWithError("raw simulation diverged from the env's trajectory");
      break;
    }
  }
  int t = 0;
  for (auto _ : state) {
    run_step(t);
    benchmark::DoNotOptimize(d->qpos[0]);
    if (++t == kCycle) t = 0;
  }
  state.SetItemsProcessed(state.iterations());
  mj_deleteData(d);
}

double ThreadSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + ts.tv_nsec * 1e-9;
}

template <typename E>
void BM_EnvOverhead(benchmark::State& state) {
  constexpr int kBlock = 100;
  E env, raw_env;
  const Recording rec = Record(env);
  Record(raw_env);  // the same model, for the raw loop's mjData
  const mjModel* m = raw_env.model();
  mjData* d = mj_makeData(m);
  const int frame_skip = env.frame_skip();
  double env_seconds = 0, raw_seconds = 0;
  int t = 0;
  for (auto _ : state) {
    // the env on steps t .. t + kBlock, then the raw simulator on the same steps
    double start = ThreadSeconds();
    for (int k = 0; k < kBlock; ++k) {
      const int i = (t + k) % kCycle;
      if (rec.reset_before[i] >= 0) env.Reset(rec.seeds[rec.reset_before[i]]);
      const StepResult r = env.Step(
          std::span<const double>(rec.actions.data() + i * rec.action_size, rec.action_size));
      benchmark::DoNotOptimize(r.reward);
    }
    env_seconds += ThreadSeconds() - start;
    start = ThreadSeconds();
    for (int k = 0; k < kBlock; ++k) {
      const int i = (t + k) % kCycle;
      if (const int episode = rec.reset_before[i]; episode >= 0) {
        mj_resetData(m, d);
        mju_copy(d->qpos, rec.qpos.data() + episode * m->nq, m->nq);
        mju_copy(d->qvel, rec.qvel.data() + episode * m->nv, m->nv);
        mj_forward(m, d);
      }
      mju_copy(d->ctrl, rec.actions.data() + i * rec.action_size, m->nu);
      for (int j = 0; j < frame_skip; ++j) mj_step(m, d);
      benchmark::DoNotOptimize(d->qpos[0]);
    }
    raw_seconds += ThreadSeconds() - start;
    t = (t + kBlock) % kCycle;
  }
  state.counters["overhead_pct"] = 100.0 * (env_seconds / raw_seconds - 1.0);
  state.SetItemsProcessed(2 * kBlock * state.iterations());
  mj_deleteData(d);
}

template <typename E>
void Register(const std::string& name) {
  benchmark::RegisterBenchmark(("BM_EnvStep/" + name).c_str(), BM_EnvStep<E>);
  benchmark::RegisterBenchmark(("BM_RawMjStep/" + name).c_str(), BM_RawMjStep<E>);
  benchmark::RegisterBenchmark(("BM_EnvOverhead/" + name).c_str(), BM_EnvOverhead<E>);
}

}  // namespace
}  // namespace qwr::envs

int main(int argc, char** argv) {
  qwr::envs::Register<qwr::envs::HalfCheetah>("HalfCheetah");
  qwr::envs::Register<qwr::envs::Hopper>("Hopper");
  qwr::envs::Register<qwr::envs::Walker2d>("Walker2d");
  qwr::envs::Register<qwr::envs::Humanoid>("Humanoid");
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
