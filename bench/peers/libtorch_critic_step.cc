// The libtorch peer of critic_step_benchmark.cc: the paper-preset QWR critic step and actor step
// (specs/qwr.md "Q network" and "Algorithm 2") written as idiomatic libtorch (C++ API, Debian
// libtorch-dev 1.13, one thread, BLAS from the libblas.so.3 alternative, which should be
// OpenBLAS). Linked into the critic_step_benchmark binary when QWR_BENCH_PEERS is ON:
//
//   BM_CriticStep/libtorch/<Env>     sample a batch + targets (NoGradGuard) + critic update
//   BM_CriticTargets/libtorch/<Env>  the targets only (on one fixed sampled batch)
//   BM_ActorStep/libtorch/<Env>      sample + critic evaluation (NoGradGuard) + policy update
//
// Same shapes and math as ours: B = 256 slices of T = 3 next states, n = 8 actions per state
// from the stored Gaussian μ (std 0.4), the target network's state part once per state and
// broadcast over the n samples, F = LSE (τ = 1) on reward-unit Q (scale 1/(1-γ) = 100), TD(λ)
// with a done mask, MSE against target/scale, gradient-norm clip 50, Adam (eps 1e-5 as trax).
// The label of every run names the BLAS library actually mapped into the process and the
// OPENBLAS_NUM_THREADS it ran with, so a run on the reference BLAS cannot pass for OpenBLAS.
#include <ATen/Parallel.h>
#include <benchmark/benchmark.h>
#include <torch/torch.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <mutex>
#include <numbers>
#include <string>

namespace qwr::bench::libtorch_peer {
namespace {

// the paper preset (specs/qwr.md, "The `paper` preset")
constexpr int64_t kBatch = 256;   // B
constexpr int64_t kMargin = 3;    // T
constexpr int64_t kSamples = 8;   // n
constexpr int64_t kHidden = 256;  // H
constexpr double kGamma = 0.99;   // γ
constexpr double kLambda = 0.95;  // TD(λ)
constexpr double kTau = 1.0;      // LSE temperature
constexpr double kStd = 0.4;      // fixed Gaussian std of μ and π
constexpr double kBeta = 1.0;     // advantage temperature
constexpr double kWMax = 20.0;    // weight clip
constexpr double kGradClip = 50.0;
constexpr double kCriticLr = 5e-4;
constexpr double kActorLr = 1e-4;
constexpr double kAdamEps = 1e-5;       // trax's Adam default (ours too)
constexpr double kLayerNormEps = 1e-6;  // trax's LayerNorm default
constexpr double kScale = 1.0 / (1.0 - kGamma);

// the replay data: as ours, 50,000 random steps in episodes of 1000
constexpr int64_t kBufferSteps = 50000;
constexpr int64_t kEpisodeLength = 1000;

struct EnvShape {
  const char* name;
  int64_t obs, action;
};

constexpr EnvShape kHalfCheetah = {"HalfCheetah", 17, 6};
constexpr EnvShape kHumanoid = {"Humanoid", 376, 17};

// The FLOP counts of critic_step_benchmark.cc, restated (that file's functions take our
// QwrSettings): dense-layer multiply-adds only, 2 FLOPs each, shared work counted once.
double QForwardFlops(double states, double n, double o, double a, double h) {
  return states * (2 * o * h + 4 * h * h) + states * n * (2 * a * h + 2 * h * h + 2 * h);
}

double QBackwardFlops(double states, double o, double a, double h) {
  return states * (2 * o * h + 12 * h * h + 2 * a * h + 4 * h);
}

double TargetFlops(const EnvShape& e) {
  return QForwardFlops(double(kBatch) * kMargin, kSamples, e.obs, e.action, kHidden);
}

double CriticStepFlops(const EnvShape& e) {
  return TargetFlops(e) + QForwardFlops(kBatch, /*n=*/1, e.obs, e.action, kHidden) +
         QBackwardFlops(kBatch, e.obs, e.action, kHidden);
}

double ActorStepFlops(const EnvShape& e) {
  const double h = kHidden, b = kBatch, o = e.obs, a = e.action;
  return QForwardFlops(b, kSamples, o, a, h) + b * (4 * o * h + 6 * h * h + 6 * h * a);
}

// Glorot-uniform weights and zero biases (as ours); the head's weights U(±head_init)
void InitLinear(torch::nn::Linear& layer, double head_init = 0) {
  torch::NoGradGuard no_grad;
  if (head_init > 0) {
    layer->weight.uniform_(-head_init, head_init);
  } else {
    torch::nn::init::xavier_uniform_(layer->weight);
  }
  layer->bias.zero_();
}

// The Q network (trax `Value` with multiplicative action injection).
class QNetworkImpl : public torch::nn::Module {
 public:
  QNetworkImpl(int64_t obs, int64_t action)
      : body1_(register_module("body1", torch::nn::Linear(obs, kHidden))),
        body2_(register_module("body2", torch::nn::Linear(kHidden, kHidden))),
        state_proj_(register_module("state_proj", torch::nn::Linear(kHidden, kHidden))),
        embed_(register_module("embed", torch::nn::Linear(action, kHidden))),
        norm_(register_module(
            "norm",
            torch::nn::LayerNorm(torch::nn::LayerNormOptions({kHidden}).eps(kLayerNormEps)))),
        hidden_(register_module("hidden", torch::nn::Linear(kHidden, kHidden))),
        head_(register_module("head", torch::nn::Linear(kHidden, 1))) {
    for (torch::nn::Linear* l : {&body1_, &body2_, &state_proj_, &embed_, &hidden_}) {
      InitLinear(*l);
    }
    InitLinear(head_, /*head_init=*/1e-6);
  }

  // Network-unit Q [S, n] of S states [S, obs] and n actions per state [S, n, action]: the
  // state part runs on S rows, broadcast (not copied) over the n samples by the gate.
  torch::Tensor forward(const torch::Tensor& obs, const torch::Tensor& actions) {
    // in-place activations on fresh Linear outputs (addmm's backward does not need them)
    const torch::Tensor x = state_proj_(body2_(body1_(obs).relu_()).relu_());
    const torch::Tensor gate = x.unsqueeze(1) * embed_(actions).tanh_();
    return head_(hidden_(norm_(gate)).relu_()).squeeze(-1);
  }

 private:
  torch::nn::Linear body1_, body2_, state_proj_, embed_;
  torch::nn::LayerNorm norm_;
  torch::nn::Linear hidden_, head_;
};
TORCH_MODULE(QNetwork);

// The Gaussian policy's mean: MLP(256, 256; ReLU) and a linear head.
class PolicyImpl : public torch::nn::Module {
 public:
  PolicyImpl(int64_t obs, int64_t action)
      : body1_(register_module("body1", torch::nn::Linear(obs, kHidden))),
        body2_(register_module("body2", torch::nn::Linear(kHidden, kHidden))),
        head_(register_module("head", torch::nn::Linear(kHidden, action))) {
    InitLinear(body1_);
    InitLinear(body2_);
    InitLinear(head_, /*head_init=*/0.01);
  }

  // The mean [B, action] of B states [B, obs].
  torch::Tensor forward(const torch::Tensor& obs) {
    return head_(torch::relu(body2_(torch::relu(body1_(obs)))));
  }

 private:
  torch::nn::Linear body1_, body2_, head_;
};
TORCH_MODULE(Policy);

// One thread for intra-op and inter-op work; the inter-op count can be set only once.
void UseOneThread() {
  static std::once_flag once;
  std::call_once(once, [] {
    torch::set_num_threads(1);
    at::set_num_interop_threads(1);
  });
}

// "blas=<dir of the mapped libblas.so.3> OPENBLAS_NUM_THREADS=<value> ..."
std::string BlasLabel() {
  std::ifstream maps("/proc/self/maps");
  std::string line, blas = "none";
  while (std::getline(maps, line)) {
    const size_t at = line.find("libblas.so");
    if (at == std::string::npos) continue;
    const size_t path = line.find('/');
    const size_t dir_end = line.rfind('/', at);
    const size_t dir_begin = line.rfind('/', dir_end - 1);
    if (path != std::string::npos && dir_end != std::string::npos && dir_begin >= path) {
      blas = line.substr(dir_begin + 1, dir_end - dir_begin - 1);
    }
    break;
  }
  const char* threads = std::getenv("OPENBLAS_NUM_THREADS");
  // glibc's malloc hands the peer's large temporaries back to the kernel unless tuned, and
  // the page faults of their next use dominate its time: say which allocator setting ran
  const char* tunables = std::getenv("GLIBC_TUNABLES");
  return "blas=" + blas + " OPENBLAS_NUM_THREADS=" + (threads ? threads : "unset") +
         " torch_threads=" + std::to_string(torch::get_num_threads()) +
         " GLIBC_TUNABLES=" + (tunables ? tunables : "unset");
}

// A replay buffer as tensors, the two networks, the target copy and the two optimizers.
class Peer {
 public:
  explicit Peer(const EnvShape& e)
      : shape_(e),
        critic_(e.obs, e.action),
        target_(e.obs, e.action),
        policy_(e.obs, e.action),
        critic_opt_(critic_->parameters(), torch::optim::AdamOptions(kCriticLr).eps(kAdamEps)),
        actor_opt_(policy_->parameters(), torch::optim::AdamOptions(kActorLr).eps(kAdamEps)) {
    // row i + 1 of obs is the next state of step i; μ's mean is stored with every state
    obs_ = torch::randn({kBufferSteps + 1, e.obs});
    mu_ = torch::rand({kBufferSteps + 1, e.action}) * 2 - 1;
    actions_ = torch::rand({kBufferSteps, e.action}) * 2 - 1;
    rewards_ = torch::randn({kBufferSteps});
    not_done_ = torch::ones({kBufferSteps});
    not_done_.slice(0, kEpisodeLength - 1, kBufferSteps, kEpisodeLength).zero_();
    // the observation normalizer, frozen
    obs_mean_ = obs_.mean(0);
    obs_inv_std_ = 1.0 / (obs_.std(0, /*unbiased=*/false) + 1e-5);
    SyncTarget();
    forward_ok_ = SharedStatePartMatchesPlain();
  }

  // Whether SharedStatePartMatchesPlain held at construction.
  bool forward_ok() const { return forward_ok_; }

  void SyncTarget() {
    torch::NoGradGuard no_grad;
    const auto from = critic_->parameters();
    auto to = target_->parameters();
    for (size_t i = 0; i < from.size(); ++i) to[i].copy_(from[i]);
  }

  // Draws the B slice starts.
  void SampleCriticBatch() {
    starts_ = torch::randint(kBufferSteps - kMargin, {kBatch}, torch::kLong);
    step_rows_ = (starts_.unsqueeze(1) + torch::arange(kMargin, torch::kLong)).flatten();
  }

  // The TD(λ) targets [B] in reward units, from 6144 target-network evaluations.
  torch::Tensor ComputeTargets() {
    torch::NoGradGuard no_grad;
    const torch::Tensor next_rows = step_rows_ + 1;  // s_1 .. s_T of every slice
    const torch::Tensor next_obs = Normalize(obs_.index_select(0, next_rows));
    const torch::Tensor next_actions =
        mu_.index_select(0, next_rows).unsqueeze(1) +
        kStd * torch::randn({kBatch * kMargin, kSamples, shape_.action});
    const torch::Tensor q = target_->forward(next_obs, next_actions) * kScale;
    // F = LSE: τ·(logsumexp(q/τ) − log n), per next state
    const torch::Tensor v =
        (kTau * (torch::logsumexp(q / kTau, /*dim=*/1) - std::log(double(kSamples))))
            .view({kBatch, kMargin});
    const torch::Tensor r = rewards_.index_select(0, step_rows_).view({kBatch, kMargin});
    const torch::Tensor live = not_done_.index_select(0, step_rows_).view({kBatch, kMargin});
    // trax's recursion backwards: td[T] = V(s_T), td[t] = r_t + live_t·γ·((1−λ)V(s_{t+1}) + λ
    // td[t+1])
    torch::Tensor td = v.select(1, kMargin - 1);
    for (int64_t t = kMargin - 1; t >= 0; --t) {
      td = r.select(1, t) +
           live.select(1, t) * kGamma * ((1 - kLambda) * v.select(1, t) + kLambda * td);
    }
    return td;
  }

  // One critic update on (s, a) of the sampled slices against `targets`; returns the loss.
  double UpdateCritic(const torch::Tensor& targets) {
    const torch::Tensor obs = Normalize(obs_.index_select(0, starts_));
    const torch::Tensor actions = actions_.index_select(0, starts_).unsqueeze(1);
    const torch::Tensor q = critic_->forward(obs, actions).squeeze(1);
    // the regression target in network units
    const torch::Tensor loss = torch::mse_loss(q, targets / kScale);
    critic_opt_.zero_grad();
    loss.backward();
    torch::nn::utils::clip_grad_norm_(critic_->parameters(), kGradClip);
    critic_opt_.step();
    return loss.item<double>();
  }

  // The target network on B·T next states: the state part once per state and broadcast over
  // the n samples must give what the plain evaluation (every state row repeated n times) gives.
  bool SharedStatePartMatchesPlain() {
    torch::NoGradGuard no_grad;
    SampleCriticBatch();
    const torch::Tensor obs = Normalize(obs_.index_select(0, step_rows_ + 1));
    const torch::Tensor actions = mu_.index_select(0, step_rows_ + 1).unsqueeze(1) +
                                  kStd * torch::randn({kBatch * kMargin, kSamples, shape_.action});
    const torch::Tensor shared = target_->forward(obs, actions);
    const torch::Tensor plain =
        target_
            ->forward(obs.repeat_interleave(kSamples, /*dim=*/0),
                      actions.reshape({kBatch * kMargin * kSamples, 1, shape_.action}))
            .view({kBatch * kMargin, kSamples});
    const double error = (shared - plain).abs().max().item<double>();
    return error <= 1e-4 * plain.abs().max().item<double>();
  }

  double CriticStep() {
    SampleCriticBatch();
    return UpdateCritic(ComputeTargets());
  }

  // One actor update: n actions per state from μ, weighted by exp(normalized advantage / β).
  double ActorStep() {
    const torch::Tensor rows = torch::randint(kBufferSteps, {kBatch}, torch::kLong);
    const torch::Tensor obs = Normalize(obs_.index_select(0, rows));
    const torch::Tensor actions = mu_.index_select(0, rows).unsqueeze(1) +
                                  kStd * torch::randn({kBatch, kSamples, shape_.action});
    torch::Tensor weights;
    {
      torch::NoGradGuard no_grad;
      const torch::Tensor q = critic_->forward(obs, actions) * kScale;
      torch::Tensor adv = q - q.mean(/*dim=*/1, /*keepdim=*/true);
      adv = (adv - adv.mean()) / (adv.std(/*unbiased=*/false) + 1e-5);
      weights = torch::exp(adv / kBeta).clamp_max(kWMax);
    }
    const torch::Tensor z = (actions - policy_->forward(obs).unsqueeze(1)) / kStd;
    const double log_norm =
        double(shape_.action) * (std::log(kStd) + 0.5 * std::log(2 * std::numbers::pi));
    const torch::Tensor log_prob = -0.5 * z.square().sum(/*dim=*/-1) - log_norm;
    const torch::Tensor loss = -(weights * log_prob).mean();
    actor_opt_.zero_grad();
    loss.backward();
    torch::nn::utils::clip_grad_norm_(policy_->parameters(), kGradClip);
    actor_opt_.step();
    return loss.item<double>();
  }

 private:
  torch::Tensor Normalize(const torch::Tensor& obs) const {
    return (obs - obs_mean_) * obs_inv_std_;
  }

  EnvShape shape_;
  QNetwork critic_, target_;
  Policy policy_;
  torch::optim::Adam critic_opt_, actor_opt_;
  torch::Tensor obs_, mu_, actions_, rewards_, not_done_;
  torch::Tensor obs_mean_, obs_inv_std_;
  torch::Tensor starts_, step_rows_;
  bool forward_ok_ = false;
};

// one peer per shape, built on first use and shared by the benchmarks of that shape
Peer& PeerFor(const EnvShape& e) {
  static std::unique_ptr<Peer> half_cheetah, humanoid;
  std::unique_ptr<Peer>& p = e.obs == kHalfCheetah.obs ? half_cheetah : humanoid;
  if (!p) {
    UseOneThread();
    torch::manual_seed(/*seed=*/0);
    p = std::make_unique<Peer>(e);
  }
  return *p;
}

// false (and the benchmark skipped with an error) if the peer's forward is wrong
bool Checked(benchmark::State& state, Peer& p) {
  if (!p.forward_ok()) {
    state.SkipWithError("libtorch peer: shared state part differs from the plain forward");
  }
  return p.forward_ok();
}

// the counters of critic_step_benchmark.cc: GFLOP as a rate and the count of one step
void SetRate(benchmark::State& state, double flops_per_iteration) {
  state.counters["GFLOP"] = benchmark::Counter(
      flops_per_iteration * 1e-9 * double(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["GFLOP_per_step"] = flops_per_iteration * 1e-9;
  state.SetLabel(BlasLabel());
}

void BM_CriticStep(benchmark::State& state, EnvShape e) {
  Peer& p = PeerFor(e);
  if (!Checked(state, p)) return;
  for (auto _ : state) benchmark::DoNotOptimize(p.CriticStep());
  SetRate(state, CriticStepFlops(e));
}

void BM_CriticTargets(benchmark::State& state, EnvShape e) {
  Peer& p = PeerFor(e);
  if (!Checked(state, p)) return;
  p.SampleCriticBatch();
  for (auto _ : state) {
    torch::Tensor targets = p.ComputeTargets();
    benchmark::DoNotOptimize(targets.data_ptr());
    benchmark::ClobberMemory();
  }
  SetRate(state, TargetFlops(e));
}

void BM_ActorStep(benchmark::State& state, EnvShape e) {
  Peer& p = PeerFor(e);
  if (!Checked(state, p)) return;
  for (auto _ : state) benchmark::DoNotOptimize(p.ActorStep());
  SetRate(state, ActorStepFlops(e));
}

// registered at static initialization (as BENCHMARK() does), under names with '/' kept
[[maybe_unused]] const bool kRegistered = [] {
  for (const EnvShape& e : {kHalfCheetah, kHumanoid}) {
    const std::string env = e.name;
    benchmark::RegisterBenchmark(("BM_CriticStep/libtorch/" + env).c_str(), BM_CriticStep, e)
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("BM_CriticTargets/libtorch/" + env).c_str(), BM_CriticTargets, e)
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("BM_ActorStep/libtorch/" + env).c_str(), BM_ActorStep, e)
        ->Unit(benchmark::kMillisecond);
  }
  return true;
}();

}  // namespace
}  // namespace qwr::bench::libtorch_peer
