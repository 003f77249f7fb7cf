// SAC's update (issue 16) at the cleanrl preset's shapes (batch B = 256, hidden H = 256, 256)
// against the machine's own float GEMM rate at the same layer shape, in one binary.
//
//   BM_SacUpdate/<Env>   two consecutive updates (an odd and an even step index, so one of
//                        them runs the delayed actor and temperature steps twice), reported
//                        per update
//   BM_SacQStep/<Env>    SampleBatch + QStep (the part every update runs)
//   BM_SacAct/<Env>      one exploring action (acting between updates)
//   BM_Gemm/256x256x256  Eigen float C(H×B) = W(H×H) · X(H×B), the hidden layer's product
//   BM_Gemm/256x256x6144 the reference shape of critic_step_benchmark
//
// <Env> is Hopper (obs 11, action 3) or HalfCheetah (obs 17, action 6). The buffer holds
// 100,000 random steps. GFLOP/s counts the multiply-adds of the dense layers performed.
#include <benchmark/benchmark.h>

#include <memory>
#include <string>
#include <vector>

#include "algorithms/replay/replay_buffer.h"
#include "algorithms/sac/sac_agent.h"
#include "bench/eigen_gemm.h"
#include "core/rng.h"
#include "core/spaces.h"

namespace qwr::algorithms::sac {
namespace bench {

struct EnvShape {
  const char* name;
  int obs, action;
};

constexpr EnvShape kHopper = {"Hopper", 11, 3};
constexpr EnvShape kHalfCheetah = {"HalfCheetah", 17, 6};

// 2 FLOPs per multiply-add of the dense layers; B columns, o obs, a actions, H hidden
//   actor forward  o→H→H→2a:                       2B(oH + H² + 2aH)
//   actor backward (dW of all, dX of the top two):  2B(oH + 2H² + 4aH)
//   Q forward      (o+a)→H→H→1:                    2B((o+a)H + H² + H)
//   Q backward     dW of all, dX of the top two (+ the input's in the actor step)
double ActorForward(double b, double o, double a, double h) {
  return 2 * b * (o * h + h * h + 2 * a * h);
}
double ActorBackward(double b, double o, double a, double h) {
  return 2 * b * (o * h + 2 * h * h + 4 * a * h);
}
double QForward(double b, double o, double a, double h) {
  return 2 * b * ((o + a) * h + h * h + h);
}
double QBackward(double b, double o, double a, double h, bool input_grad) {
  return 2 * b * ((o + a) * h * (input_grad ? 2 : 1) + 2 * h * h + 2 * h);
}

// Q step: the policy at the next states, two target and two online forwards, two backwards
double QStepFlops(const SacSettings& s, const EnvShape& e) {
  const double b = s.batch_size, h = s.hidden.back(), o = e.obs, a = e.action;
  return ActorForward(b, o, a, h) + 4 * QForward(b, o, a, h) + 2 * QBackward(b, o, a, h, false);
}

// per update on average: the Q step, one actor step (forward, two Q forwards and input
// backwards, actor backward) and one temperature step (a forward); policy_frequency = 2 runs
// two of each every second update
double UpdateFlops(const SacSettings& s, const EnvShape& e) {
  const double b = s.batch_size, h = s.hidden.back(), o = e.obs, a = e.action;
  const double actor = ActorForward(b, o, a, h) + 2 * QForward(b, o, a, h) +
                       2 * QBackward(b, o, a, h, true) + ActorBackward(b, o, a, h);
  return QStepFlops(s, e) + actor + ActorForward(b, o, a, h);
}

struct Fixture {
  SacSettings settings;
  std::unique_ptr<SacAgent> agent;
  std::unique_ptr<replay::ReplayBuffer> buffer;
  std::vector<double> obs, action;
  std::vector<float> mu;
};

std::unique_ptr<Fixture> MakeFixture(const EnvShape& e) {
  auto f = std::make_unique<Fixture>();
  f->settings.learning_starts = 0;
  const core::Spaces spaces{{e.obs},
                            core::ActionSpace::Box(std::vector<double>(e.action, -1.0),
                                                   std::vector<double>(e.action, 1.0))};
  f->agent = std::make_unique<SacAgent>(f->settings, spaces, /*seed=*/0);
  f->buffer = std::make_unique<replay::ReplayBuffer>(e.obs, e.action, f->agent->dist_param_size(),
                                                     f->agent->schedule().capacity);
  core::Rng rng(/*seed=*/7);
  f->obs.resize(e.obs);
  f->action.resize(e.action);
  f->mu.resize(f->agent->dist_param_size());
  for (int step = 0; step < 100000; ++step) {
    for (double& x : f->obs) x = rng.Normal();
    for (double& x : f->action) x = rng.Uniform(-1, 1);
    const bool last = (step + 1) % 1000 == 0;
    f->buffer->AddStep(f->obs, f->mu, f->action, rng.Normal(), /*terminated=*/false, last);
    if (last) f->buffer->AddFinal(f->obs, f->mu);
  }
  return f;
}

Fixture& FixtureFor(const EnvShape& e) {
  static std::unique_ptr<Fixture> hopper, cheetah;
  std::unique_ptr<Fixture>& f = e.obs == kHopper.obs ? hopper : cheetah;
  if (!f) f = MakeFixture(e);
  return *f;
}

void SetRate(benchmark::State& state, double flops_per_iteration, double items = 1) {
  state.counters["GFLOP"] = benchmark::Counter(
      flops_per_iteration * 1e-9 * double(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["updates"] =
      benchmark::Counter(items * double(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_SacUpdate(benchmark::State& state, EnvShape e) {
  Fixture& f = FixtureFor(e);
  int64_t step = 1;
  for (auto _ : state) {
    f.agent->Update(*f.buffer, step++);
    f.agent->Update(*f.buffer, step++);
  }
  SetRate(state, 2 * UpdateFlops(f.settings, e), /*items=*/2);
}

void BM_SacQStep(benchmark::State& state, EnvShape e) {
  Fixture& f = FixtureFor(e);
  for (auto _ : state) {
    f.agent->SampleBatch(*f.buffer);
    f.agent->QStep();
  }
  SetRate(state, QStepFlops(f.settings, e));
}

void BM_SacAct(benchmark::State& state, EnvShape e) {
  Fixture& f = FixtureFor(e);
  for (auto _ : state) {
    f.agent->Act(f.obs, ActMode::kExplore, f.action, f.mu);
    benchmark::DoNotOptimize(f.action.data());
  }
}

void BM_Gemm(benchmark::State& state, int m, int k, int n) {
  nn::ConfigureEigenForReproducibility();
  SetRate(state, bench_common::TimeEigenGemm(state, m, k, n));
}

void RegisterAll() {
  benchmark::RegisterBenchmark("BM_Gemm/256x256x256", BM_Gemm, 256, 256, 256)
      ->Unit(benchmark::kMicrosecond);
  // critic_step_benchmark's reference shape, for comparison across the two binaries
  benchmark::RegisterBenchmark("BM_Gemm/256x256x6144", BM_Gemm, 256, 256, 6144)
      ->Unit(benchmark::kMillisecond);
  for (const EnvShape& e : {kHopper, kHalfCheetah}) {
    benchmark::RegisterBenchmark((std::string("BM_SacUpdate/") + e.name).c_str(), BM_SacUpdate, e)
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark((std::string("BM_SacQStep/") + e.name).c_str(), BM_SacQStep, e)
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark((std::string("BM_SacAct/") + e.name).c_str(), BM_SacAct, e)
        ->Unit(benchmark::kMicrosecond);
  }
}

}  // namespace bench
}  // namespace qwr::algorithms::sac

int main(int argc, char** argv) {
  qwr::algorithms::sac::bench::RegisterAll();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
