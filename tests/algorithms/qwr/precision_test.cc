// Reproducibility and precision of the QWR steps on this build's GEMM backend: two agents of
// one seed give the same bits after critic and actor steps (fp32 and bf16), the precision
// parameter leaves default run ids alone, and the bf16 critic targets stay within their stated
// tolerance of the fp32 ones.
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "algorithms/nn/gemm.h"
#include "algorithms/qwr/qwr_agent.h"
#include "algorithms/replay/replay_buffer.h"
#include "core/spaces.h"

namespace qwr::algorithms::qwr {
namespace {

core::Spaces Spaces() {
  return {{11}, core::ActionSpace::Box(std::vector<double>(3, -1.0), std::vector<double>(3, 1.0))};
}

QwrSettings Small(Precision precision) {
  QwrSettings s;
  s.batch_size = 32;
  s.hidden = {64, 64};
  s.n_samples = 4;
  s.precision = precision;
  return s;
}

void Fill(replay::ReplayBuffer& buffer, int obs, int act, int dist) {
  core::Rng rng(9);
  std::vector<double> o(obs), a(act);
  std::vector<float> mu(dist);
  for (int step = 0; step < 400; ++step) {
    for (double& x : o) x = rng.Normal();
    for (double& x : a) x = rng.Uniform(-1, 1);
    for (float& m : mu) m = static_cast<float>(rng.Uniform(-0.5, 0.5));
    const bool last = (step + 1) % 100 == 0;
    buffer.AddStep(o, mu, a, rng.Normal(), /*terminated=*/false, /*truncated=*/last);
    if (last) buffer.AddFinal(o, mu);
  }
}

// a few synced critic and actor steps; the bits of every parameter afterwards
uint64_t TrainedHash(Precision precision) {
  const core::Spaces spaces = Spaces();
  QwrAgent agent(Small(precision), spaces, /*seed=*/4);
  replay::ReplayBuffer buffer(11, 3, agent.dist_param_size(), agent.schedule().capacity);
  Fill(buffer, 11, 3, agent.dist_param_size());
  agent.UpdateNormalizer(buffer);
  for (int i = 0; i < 6; ++i) {
    if (i % 3 == 0) agent.SyncTarget();
    agent.SampleCriticBatch(buffer);
    agent.ComputeTargets(buffer);
    agent.UpdateCritic(buffer);
    agent.ActorStep(buffer);
  }
  return agent.critic().ParameterHash() ^ (agent.target_network().ParameterHash() << 1);
}

TEST_CASE("Same build, same seed: the same bits after critic and actor steps") {
  CHECK(TrainedHash(Precision::kFp32) == TrainedHash(Precision::kFp32));
  if (nn::HaveBf16Gemm()) {
    CHECK(TrainedHash(Precision::kBf16) == TrainedHash(Precision::kBf16));
    CHECK(TrainedHash(Precision::kBf16) != TrainedHash(Precision::kFp32));
  }
}

// work is split by whole column blocks, so the thread count does not change a single bit
TEST_CASE("Two GEMM threads give the bits of one") {
  if (nn::GemmBackend().name != "libxsmm") {
    CHECK_THROWS_WITH(nn::SetGemmThreads(2), Catch::Contains("libxsmm"));
    return;
  }
  const uint64_t one = TrainedHash(Precision::kFp32);
  nn::SetGemmThreads(2);
  CHECK(nn::GemmBackendString().find("threads=2") != std::string::npos);
  const uint64_t two = TrainedHash(Precision::kFp32);
  const uint64_t two_bf16 = TrainedHash(Precision::kBf16);
  nn::SetGemmThreads(1);
  CHECK(one == two);
  CHECK(two_bf16 == TrainedHash(Precision::kBf16));
}

TEST_CASE("precision enters the settings text only when it is bf16") {
  const auto& spec = QwrSpec();
  QwrSettings s;
  CHECK(spec.Canonical(s).find("precision") == std::string::npos);
  s.precision = Precision::kBf16;
  CHECK(spec.Canonical(s).find("precision=bf16\n") != std::string::npos);
}

// the bf16 target network changes each target by at most 2 % of the batch's largest |target|
// (targets are 1/(1-γ)-scaled Q values plus rewards; fp32 accumulation, fp32 master weights)
TEST_CASE("bf16 critic targets stay within 2 % of the fp32 targets") {
  if (!nn::HaveBf16Gemm()) {
    CHECK_THROWS_WITH(QwrAgent(Small(Precision::kBf16), Spaces(), 4), Catch::Contains("libxsmm"));
    return;
  }
  const core::Spaces spaces = Spaces();
  QwrAgent fp32(Small(Precision::kFp32), spaces, /*seed=*/4);
  QwrAgent bf16(Small(Precision::kBf16), spaces, /*seed=*/4);
  replay::ReplayBuffer buffer(11, 3, fp32.dist_param_size(), fp32.schedule().capacity);
  Fill(buffer, 11, 3, fp32.dist_param_size());
  // random critic parameters, far from the ±1e-6 head's start, copied into both
  core::Rng rng(11);
  auto a = fp32.critic().Params(), b = bf16.critic().Params();
  for (size_t i = 0; i < a.size(); ++i) {
    for (Eigen::Index j = 0; j < a[i].size; ++j) {
      a[i].value[j] = b[i].value[j] = static_cast<float>(rng.Uniform(-0.3, 0.3));
    }
  }
  for (QwrAgent* agent : {&fp32, &bf16}) {
    agent->UpdateNormalizer(buffer);
    agent->SyncTarget();
    agent->SampleCriticBatch(buffer);
    agent->ComputeTargets(buffer);
  }
  const auto& t32 = fp32.targets();
  const auto& t16 = bf16.targets();
  REQUIRE(t32.size() == t16.size());
  double scale = 0, worst = 0;
  for (Eigen::Index i = 0; i < t32.size(); ++i) {
    scale = std::max(scale, std::abs(double(t32[i])));
    worst = std::max(worst, std::abs(double(t16[i]) - double(t32[i])));
  }
  REQUIRE(scale > 1.0);
  CHECK(worst <= 0.02 * scale);
  CHECK(worst > 0.0);
}

}  // namespace
}  // namespace qwr::algorithms::qwr
