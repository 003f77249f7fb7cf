// The QWR hot loop at paper-preset shapes (batch B = 256, n = 8 samples, margin T = 3, hidden
// H = 256, 256) against the machine's own float GEMM rate, in one binary.
//
//   BM_CriticStep/ours/<Env>     SampleCriticBatch + ComputeTargets + UpdateCritic
//   BM_CriticTargets/ours/<Env>  ComputeTargets only (on one fixed sampled batch)
//   BM_ActorStep/ours/<Env>      ActorStep (sampling, critic evaluation, policy update)
//   BM_Gemm/<m>x<k>x<n>          Eigen float C(m×n) = A(m×k) · B(k×n)
//   BM_BackendGemm/<m>x<k>x<n>   the same product through the networks' GEMM backend
//   .../ours_bf16/<Env>          CriticStep and CriticTargets with precision = bf16
//
// <Env> is HalfCheetah (obs 17, action 6) or Humanoid (obs 376, action 17). The replay buffer
// holds 50,000 random steps of that shape in episodes of 1000 steps, each ending in a time-limit
// truncation and its final row. GFLOP/s counts only the multiply-adds of the dense layers
// actually performed (see the FLOP functions below); GEMM counts 2·m·n·k.
#include <benchmark/benchmark.h>

#include <memory>
#include <string>
#include <vector>

#include "algorithms/nn/gemm.h"
#include "algorithms/qwr/qwr_agent.h"
#include "algorithms/replay/replay_buffer.h"
#include "bench/eigen_gemm.h"
#include "core/rng.h"
#include "core/spaces.h"

namespace qwr::algorithms::qwr {
namespace bench {

constexpr int kBufferSteps = 50000;
constexpr int kEpisodeLength = 1000;

struct EnvShape {
  const char* name;
  int obs, action;
};

constexpr EnvShape kHalfCheetah = {"HalfCheetah", 17, 6};
constexpr EnvShape kHumanoid = {"Humanoid", 376, 17};

// FLOPs of the dense layers only (2 per multiply-add); biases, tanh, LayerNorm, ReLU, the
// aggregate, TD(λ) and Adam are O(H) per column or per parameter and left out.
//
// Q network per call on S states and S·n actions, o = obs size, a = action size:
//   state part, once per state:  body o→H→H and state projection H→H: 2oH + 2H² + 2H²
//   action part, per action:     embedding a→H, hidden H→H, head H→1:  2aH + 2H² + 2H
double QForwardFlops(double states, double n, double o, double a, double h) {
  return states * (2 * o * h + 4 * h * h) + states * n * (2 * a * h + 2 * h * h + 2 * h);
}

// Q network backward on B states with one action each: dW of every layer, dX of every layer
// except the first body layer and the embedding (their inputs need no gradient):
//   body 2oH + 4H², state projection 4H², embedding 2aH, hidden 4H², head 2H + 2H
double QBackwardFlops(double states, double o, double a, double h) {
  return states * (2 * o * h + 12 * h * h + 2 * a * h + 4 * h);
}

// targets: the target network on B·T next states with n actions each
double TargetFlops(const QwrSettings& s, const EnvShape& e) {
  const double h = s.hidden.back();
  return QForwardFlops(double(s.batch_size) * s.margin, s.n_samples, e.obs, e.action, h);
}

// critic step: targets, then forward and backward on B (state, buffer action) pairs
double CriticStepFlops(const QwrSettings& s, const EnvShape& e) {
  const double h = s.hidden.back(), b = s.batch_size;
  return TargetFlops(s, e) + QForwardFlops(b, /*n=*/1, e.obs, e.action, h) +
         QBackwardFlops(b, e.obs, e.action, h);
}

// actor step: the critic on B states × n actions, then the policy o→H→H→a forward on B states
// (2oH + 2H² + 2Ha) and backward (dW of all three layers, dX of the last two:
// 2oH + 4H² + 4Ha)
double ActorStepFlops(const QwrSettings& s, const EnvShape& e) {
  const double h = s.hidden.back(), b = s.batch_size, o = e.obs, a = e.action;
  return QForwardFlops(b, s.n_samples, o, a, h) + b * (4 * o * h + 6 * h * h + 6 * h * a);
}

core::Spaces SpacesOf(const EnvShape& e) {
  return {{e.obs},
          core::ActionSpace::Box(std::vector<double>(e.action, -1.0),
                                 std::vector<double>(e.action, 1.0))};
}

// a buffer of random steps and a paper-preset agent whose normalizer has seen it
struct Fixture {
  QwrSettings settings;
  std::unique_ptr<replay::ReplayBuffer> buffer;
  std::unique_ptr<QwrAgent> agent;
};

std::unique_ptr<Fixture> MakeFixture(const EnvShape& e, const QwrSettings& settings = {},
                                     int buffer_steps = kBufferSteps) {
  auto f = std::make_unique<Fixture>();
  f->settings = settings;
  const core::Spaces spaces = SpacesOf(e);
  f->agent = std::make_unique<QwrAgent>(f->settings, spaces, /*seed=*/0);
  const int dist = f->agent->dist_param_size();
  f->buffer =
      std::make_unique<replay::ReplayBuffer>(e.obs, e.action, dist, f->agent->schedule().capacity);
  core::Rng rng(/*seed=*/7);
  std::vector<double> obs(e.obs), action(e.action);
  std::vector<float> mu(dist);
  auto draw_state = [&] {
    for (double& x : obs) x = rng.Normal();
    for (float& m : mu) m = static_cast<float>(rng.Uniform(-1, 1));
  };
  for (int step = 0; step < buffer_steps; ++step) {
    draw_state();
    for (double& x : action) x = rng.Uniform(-1, 1);
    const bool last = (step + 1) % kEpisodeLength == 0;
    f->buffer->AddStep(obs, mu, action, /*reward=*/rng.Normal(), /*terminated=*/false,
                       /*truncated=*/last);
    if (last) {
      draw_state();
      f->buffer->AddFinal(obs, mu);
      // one episode per iteration, as the paper's 1000 steps per iteration
      f->buffer->EndIteration();
    }
  }
  f->agent->UpdateNormalizer(*f->buffer);
  f->agent->SyncTarget();
  return f;
}

// one fixture per shape and precision, built on first use and shared by the benchmarks of that
// shape
Fixture& FixtureFor(const EnvShape& e, Precision precision = Precision::kFp32) {
  static std::unique_ptr<Fixture> fixtures[2][2];
  std::unique_ptr<Fixture>& f =
      fixtures[e.obs == kHalfCheetah.obs ? 0 : 1][precision == Precision::kBf16 ? 1 : 0];
  if (!f) {
    QwrSettings s;
    s.precision = precision;
    f = MakeFixture(e, s);
  }
  return *f;
}

void SetRate(benchmark::State& state, double flops_per_iteration) {
  // shown as GFLOP=<rate>/s; GFLOP_per_step is the count of one iteration
  state.counters["GFLOP"] = benchmark::Counter(
      flops_per_iteration * 1e-9 * double(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["GFLOP_per_step"] = flops_per_iteration * 1e-9;
}

void BM_CriticStep(benchmark::State& state, EnvShape e, Precision precision) {
  Fixture& f = FixtureFor(e, precision);
  for (auto _ : state) {
    f.agent->SampleCriticBatch(*f.buffer);
    f.agent->ComputeTargets(*f.buffer);
    benchmark::DoNotOptimize(f.agent->UpdateCritic(*f.buffer));
  }
  SetRate(state, CriticStepFlops(f.settings, e));
}

// the critic step with the products on `threads` GEMM threads (qwr run --threads); the bits are
// those of one thread. On a machine whose cores are busy with other work this measures the
// contention, not the scaling: read it next to the 1-thread row of the same run.
void BM_CriticStepThreads(benchmark::State& state, EnvShape e, int threads) {
  Fixture& f = FixtureFor(e);
  nn::SetGemmThreads(threads);
  for (auto _ : state) {
    f.agent->SampleCriticBatch(*f.buffer);
    f.agent->ComputeTargets(*f.buffer);
    benchmark::DoNotOptimize(f.agent->UpdateCritic(*f.buffer));
  }
  nn::SetGemmThreads(1);
  SetRate(state, CriticStepFlops(f.settings, e));
}

void BM_CriticTargets(benchmark::State& state, EnvShape e, Precision precision) {
  Fixture& f = FixtureFor(e, precision);
  f.agent->SampleCriticBatch(*f.buffer);
  for (auto _ : state) {
    f.agent->ComputeTargets(*f.buffer);
    benchmark::DoNotOptimize(f.agent->targets().data());
    benchmark::ClobberMemory();
  }
  SetRate(state, TargetFlops(f.settings, e));
}

void BM_ActorStep(benchmark::State& state, EnvShape e) {
  Fixture& f = FixtureFor(e);
  for (auto _ : state) benchmark::DoNotOptimize(f.agent->ActorStep(*f.buffer));
  SetRate(state, ActorStepFlops(f.settings, e));
}

// the critic's dominant product: hidden weights (H × H) times the B·T·n = 6144 action columns;
// with the cache sizes pinned as the networks pin them (`pinned`), or with Eigen's own query of
// the CPU (only meaningful before anything pinned them: these run first, registered first)
void Gemm(benchmark::State& state, int m, int k, int n, bool pinned) {
  if (pinned) nn::ConfigureEigenForReproducibility();
  SetRate(state, bench_common::TimeEigenGemm(state, m, k, n));
}

void BM_Gemm(benchmark::State& state, int m, int k, int n) { Gemm(state, m, k, n, true); }

// the same product through the networks' backend (algorithms/nn/gemm.h): the best single-thread
// sgemm of this build (libxsmm; Eigen in the portable build), the reference for "% of GEMM"
void BM_BackendGemm(benchmark::State& state, int m, int k, int n) {
  SetRate(state, bench_common::TimeGemm(state, m, k, n, [](const Matf& a, const Matf& b, Matf& c) {
            nn::MatMul<float>(a, /*trans_a=*/false, b, /*trans_b=*/false, c);
          }));
  state.SetLabel(nn::GemmBackendString());
}

void BM_GemmCpuCache(benchmark::State& state, int m, int k, int n) { Gemm(state, m, k, n, false); }

// registered by hand: names keep their '/' exactly, and the CPU-cache GEMM runs first (before
// the networks pin Eigen's cache sizes)
// scaling of one critic step with batch size, samples, margin and observation size (paper
// preset otherwise; a 10,000-step buffer, since the step's cost does not depend on its size)
void BM_CriticStepScaling(benchmark::State& state, int batch, int n, int margin, int obs) {
  QwrSettings s;
  s.batch_size = batch;
  s.n_samples = n;
  s.margin = margin;
  const EnvShape e = {"scaling", obs, kHalfCheetah.action};
  auto f = MakeFixture(e, s, /*buffer_steps=*/10000);
  for (auto _ : state) {
    f->agent->SampleCriticBatch(*f->buffer);
    f->agent->ComputeTargets(*f->buffer);
    benchmark::DoNotOptimize(f->agent->UpdateCritic(*f->buffer));
  }
  SetRate(state, CriticStepFlops(s, e));
}

// one target-sync interval of the paper preset (update_frequency critic steps), directly and
// with the target cache (which first computes V_F of all 50,000 buffer states)
void BM_SyncInterval(benchmark::State& state, bool cache) {
  QwrSettings s;
  s.target_cache = cache;
  auto f = MakeFixture(kHalfCheetah, s);
  for (auto _ : state) {
    f->agent->SyncTarget();
    if (cache) f->agent->RefreshTargetCache(*f->buffer);
    for (int i = 0; i < s.update_frequency; ++i) {
      f->agent->SampleCriticBatch(*f->buffer);
      f->agent->ComputeTargets(*f->buffer);
      benchmark::DoNotOptimize(f->agent->UpdateCritic(*f->buffer));
    }
  }
}

// one whole training iteration (100 critic + 100 actor steps, the normalizer update and the
// buffer-fit diagnostics) against the replay buffer's size
void BM_TrainIteration(benchmark::State& state, int buffer_steps) {
  QwrSettings s;
  s.n_critic_steps = 100;
  s.n_actor_steps = 100;
  auto f = MakeFixture(kHalfCheetah, s, buffer_steps);
  int iteration = 0;
  for (auto _ : state) benchmark::DoNotOptimize(f->agent->Train(*f->buffer, iteration++));
  state.counters["buffer_steps"] = buffer_steps;
}

void RegisterScaling() {
  const int kDefaults[4] = {256, 8, 3, 17};
  auto add = [](int b, int n, int t, int o) {
    const std::string name = "BM_CriticStepScaling/batch:" + std::to_string(b) +
                             "/n:" + std::to_string(n) + "/T:" + std::to_string(t) +
                             "/obs:" + std::to_string(o);
    benchmark::RegisterBenchmark(name.c_str(), BM_CriticStepScaling, b, n, t, o)
        ->Unit(benchmark::kMillisecond);
  };
  for (int b : {64, 128, 512}) add(b, kDefaults[1], kDefaults[2], kDefaults[3]);
  for (int n : {1, 2, 4, 16}) add(kDefaults[0], n, kDefaults[2], kDefaults[3]);
  for (int t : {1, 2, 5}) add(kDefaults[0], kDefaults[1], t, kDefaults[3]);
  for (int o : {17, 111, 376}) add(kDefaults[0], kDefaults[1], kDefaults[2], o);
  benchmark::RegisterBenchmark("BM_SyncInterval/ours/HalfCheetah/direct", BM_SyncInterval, false)
      ->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("BM_SyncInterval/ours/HalfCheetah/cache", BM_SyncInterval, true)
      ->Unit(benchmark::kMillisecond);
  for (int steps : {2000, 10000, 50000}) {
    benchmark::RegisterBenchmark(("BM_TrainIteration/buffer:" + std::to_string(steps)).c_str(),
                                 BM_TrainIteration, steps)
        ->Unit(benchmark::kMillisecond);
  }
}

void RegisterAll() {
  benchmark::RegisterBenchmark("BM_GemmCpuCache/256x256x6144", BM_GemmCpuCache, /*m=*/256,
                               /*k=*/256, /*n=*/6144)
      ->Unit(benchmark::kMillisecond);
  for (const EnvShape& e : {kHalfCheetah, kHumanoid}) {
    const std::string env = e.name;
    benchmark::RegisterBenchmark(("BM_CriticStep/ours/" + env).c_str(), BM_CriticStep, e,
                                 Precision::kFp32)
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("BM_CriticTargets/ours/" + env).c_str(), BM_CriticTargets, e,
                                 Precision::kFp32)
        ->Unit(benchmark::kMillisecond);
    if (nn::GemmBackend().name == "libxsmm") {
      for (int threads : {1, 2}) {
        benchmark::RegisterBenchmark(
            ("BM_CriticStep/ours/" + env + "/threads:" + std::to_string(threads)).c_str(),
            BM_CriticStepThreads, e, threads)
            ->Unit(benchmark::kMillisecond)
            ->UseRealTime();
      }
    }
    // precision = bf16 (the target network's evaluation), where the build has bf16 kernels
    if (nn::HaveBf16Gemm()) {
      benchmark::RegisterBenchmark(("BM_CriticStep/ours_bf16/" + env).c_str(), BM_CriticStep, e,
                                   Precision::kBf16)
          ->Unit(benchmark::kMillisecond);
      benchmark::RegisterBenchmark(("BM_CriticTargets/ours_bf16/" + env).c_str(), BM_CriticTargets,
                                   e, Precision::kBf16)
          ->Unit(benchmark::kMillisecond);
    }
    benchmark::RegisterBenchmark(("BM_ActorStep/ours/" + env).c_str(), BM_ActorStep, e)
        ->Unit(benchmark::kMillisecond);
  }
  // the critic's dominant product (H × H times the B·T·n action columns), the actor-step and
  // Humanoid state-part shapes
  const int shapes[][3] = {{256, 256, 6144}, {256, 256, 2048}, {256, 376, 768}};
  for (const auto& m : shapes) {
    const std::string name =
        "BM_Gemm/" + std::to_string(m[0]) + "x" + std::to_string(m[1]) + "x" + std::to_string(m[2]);
    benchmark::RegisterBenchmark(name.c_str(), BM_Gemm, m[0], m[1], m[2])
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("BM_BackendGemm/" + name.substr(8)).c_str(), BM_BackendGemm, m[0],
                                 m[1], m[2])
        ->Unit(benchmark::kMillisecond);
  }
}

}  // namespace bench
}  // namespace qwr::algorithms::qwr

int main(int argc, char** argv) {
  qwr::algorithms::qwr::bench::RegisterAll();
  qwr::algorithms::qwr::bench::RegisterScaling();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
