// The Q network's two evaluation paths of the blocked backend against each other (the
// column-blocked Evaluate and the whole-matrix training Forward compute the same function), and
// bf16 evaluation against fp32 with its stated tolerance.
#include <catch2/catch.hpp>
#include <cmath>

#include "algorithms/nn/gemm.h"
#include "algorithms/nn/q_network.h"
#include "core/rng.h"

namespace qwr::nn {
namespace {

Mat<float> Random(Eigen::Index rows, Eigen::Index cols, uint64_t seed, double scale) {
  core::Rng rng(seed);
  Mat<float> m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) {
    m.data()[i] = static_cast<float>(scale * rng.Normal());
  }
  return m;
}

// paper-sized network (HalfCheetah shapes), a head large enough that q is far from zero
QNetworkSpec PaperSpec(bool discrete) {
  QNetworkSpec spec;
  spec.body = BodySpec::Mlp(/*obs_size=*/17, {256, 256});
  spec.width = 256;
  if (discrete) {
    spec.num_actions = 5;
  } else {
    spec.action_dim = 6;
  }
  spec.head_init = 0.1;
  return spec;
}

Mat<float> Actions(bool discrete, Eigen::Index cols, uint64_t seed) {
  if (!discrete) return Random(6, cols, seed, 1.0);
  core::Rng rng(seed);
  Mat<float> a(1, cols);
  for (Eigen::Index k = 0; k < cols; ++k) a(0, k) = static_cast<float>(rng.UniformInt(5));
  return a;
}

TEST_CASE("Blocked evaluation equals the training forward (continuous and discrete)") {
  for (bool discrete : {false, true}) {
    CAPTURE(discrete);
    QNetwork<float> net(PaperSpec(discrete));
    core::Rng rng(1);
    net.Init(rng);
    // 25 states × 7 samples = 175 columns: not a multiple of the block
    const int b = 25, n = 7;
    const Mat<float> obs = Random(17, b, 2, 1.0), actions = Actions(discrete, b * n, 3);
    const Mat<float> q_eval = net.Evaluate(obs, actions, n);
    const Mat<float> q_train = net.Forward(obs, actions, n);
    const double scale = q_train.cwiseAbs().maxCoeff();
    REQUIRE(scale > 1e-3);
    CHECK((q_eval - q_train).cwiseAbs().maxCoeff() <= 1e-5 * scale);
  }
}

// bf16 rounds each operand of the state projection and the hidden layer to 8 significant bits
// (relative error ≤ 2^-9); with fp32 accumulation the stated tolerance is 2 % of max |q| for
// every q of a paper-sized network. A bf16 network refuses the training forward.
TEST_CASE("bf16 evaluation stays within 2 % of max |q| of the fp32 evaluation") {
  QNetwork<float> fp32(PaperSpec(false));
  core::Rng rng(1);
  fp32.Init(rng);
  if (!HaveBf16Gemm()) {
    CHECK_THROWS_WITH(fp32.SetBf16(true), Catch::Contains("libxsmm"));
    return;
  }
  QNetwork<float> bf16(PaperSpec(false));
  bf16.SetBf16(true);
  bf16.CopyParamsFrom(fp32);
  const int b = 96, n = 8;
  const Mat<float> obs = Random(17, b, 2, 1.0), actions = Actions(false, b * n, 3);
  const Mat<float> q32 = fp32.Evaluate(obs, actions, n);
  const Mat<float> q16 = bf16.Evaluate(obs, actions, n);
  const double scale = q32.cwiseAbs().maxCoeff();
  REQUIRE(scale > 1e-3);
  const double worst = (q16 - q32).cwiseAbs().maxCoeff();
  CHECK(worst <= 0.02 * scale);
  // and it is not the fp32 path by accident: rounding is visible
  CHECK(worst > 0.0);
  CHECK_THROWS_WITH(bf16.Forward(obs, actions, n), Catch::Contains("bf16"));
  // the master weights stay fp32 and equal
  CHECK(bf16.ParameterHash() == fp32.ParameterHash());
}

}  // namespace
}  // namespace qwr::nn
