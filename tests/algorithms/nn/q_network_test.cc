// The Q network: gradients w.r.t. all parameters, the shared state path against a naive
// per-(state, action) evaluation written here from the definition, and save/load.
#include "algorithms/nn/q_network.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>

#include "algorithms/nn/policy_network.h"
#include "tests/algorithms/nn/grad_check.h"

namespace qwr::nn {
namespace {

using testing::RandomMatrix;
using testing::WorstBlockError;

QNetworkSpec ContinuousSpec() {
  QNetworkSpec spec;
  spec.body = BodySpec::Mlp(/*obs_size=*/5, {7, 6});
  spec.width = 8;
  spec.action_dim = 3;
  spec.head_init = 0.5;  // a large head so that every gradient is well above rounding
  return spec;
}

QNetworkSpec DiscreteSpec() {
  QNetworkSpec spec;
  spec.body = BodySpec{{2, 5, 5}, {{3, 3, 1}}, {6}, ActivationKind::kRelu};
  spec.width = 8;
  spec.num_actions = 4;
  spec.head_init = 0.5;
  return spec;
}

// q for one state and one action straight from the definition, reading the parameters in the
// documented order: body layers (W, b)…, state projection, embedding, LayerNorm, hidden, head.
double NaiveQ(const ParamList<double>& p, int body_layers, int width, const Eigen::VectorXd& obs,
              const Eigen::VectorXd& action, bool discrete) {
  auto mat = [&](int i, Eigen::Index rows) {
    return Eigen::Map<const Eigen::MatrixXd>(p[i].value, rows, p[i].size / rows);
  };
  auto vec = [&](int i) { return Eigen::Map<const Eigen::VectorXd>(p[i].value, p[i].size); };
  Eigen::VectorXd f = obs;
  int i = 0;
  for (int l = 0; l < body_layers; ++l, i += 2) {
    const Eigen::Index rows = p[i + 1].size;
    f = (mat(i, rows) * f + vec(i + 1)).cwiseMax(0.0);
  }
  const Eigen::VectorXd x = mat(i, width) * f + vec(i + 1);
  Eigen::VectorXd e;
  if (discrete) {
    // an embedding without bias (trax models/rl.py:81-84): one block fewer from here on
    e = mat(i + 2, width).col(static_cast<int>(action(0)));
    i -= 1;
  } else {
    e = mat(i + 2, width) * action + vec(i + 3);
  }
  Eigen::VectorXd g = x.array() * e.array().tanh();
  const double mean = g.mean();
  const double var = (g.array() - mean).square().mean();
  Eigen::VectorXd h = (g.array() - mean) / std::sqrt(var + 1e-6);
  h = h.cwiseProduct(vec(i + 4)) + vec(i + 5);
  const Eigen::VectorXd z = (mat(i + 6, width) * h + vec(i + 7)).cwiseMax(0.0);
  return (mat(i + 8, 1) * z)(0) + vec(i + 9)(0);
}

TEST_CASE("The shared-state Q path equals a naive per-(state, action) evaluation") {
  ConfigureEigenForReproducibility();
  core::Rng rng(11);
  const int b = 4, n = 3;
  QNetwork<double> net(ContinuousSpec());
  net.Init(rng);
  const Eigen::MatrixXd obs = RandomMatrix(5, b, rng), act = RandomMatrix(3, b * n, rng);
  const Eigen::MatrixXd q = net.Evaluate(obs, act, n);
  const Eigen::MatrixXd q_train = net.Forward(obs, act, n);
  REQUIRE(q.cols() == b * n);
  const ParamList<double> params = net.Params();
  for (int i = 0; i < b; ++i) {
    for (int j = 0; j < n; ++j) {
      const double naive = NaiveQ(params, /*body_layers=*/2, /*width=*/8, obs.col(i),
                                  act.col(i * n + j), /*discrete=*/false);
      CHECK(q(0, i * n + j) == Approx(naive).epsilon(1e-12).margin(1e-12));
      CHECK(q_train(0, i * n + j) == Approx(naive).epsilon(1e-12).margin(1e-12));
    }
  }
}

TEST_CASE("The discrete action embedding has no bias, as trax's Embedding") {
  // trax models/rl.py:81-84: tl.Embedding for discrete actions, tl.Dense for continuous ones
  // the same body for both, so that the block counts differ only after it
  QNetworkSpec d = DiscreteSpec(), c = ContinuousSpec();
  d.body = c.body = BodySpec::Mlp(/*obs_size=*/5, {6});
  QNetwork<double> dn(d), cn(c);
  CHECK(cn.Params().size() == dn.Params().size() + 1);
}

TEST_CASE("The discrete Q path looks up the embedding column of each action") {
  ConfigureEigenForReproducibility();
  core::Rng rng(12);
  // an MLP body here so that NaiveQ can read it; the conv body is covered by the gradient test
  QNetworkSpec spec = DiscreteSpec();
  spec.body = BodySpec::Mlp(/*obs_size=*/5, {6});
  QNetwork<double> net(spec);
  net.Init(rng);
  const int b = 3, n = 4;  // every action enumerated, as for n = |A|
  const Eigen::MatrixXd obs = RandomMatrix(5, b, rng);
  Eigen::MatrixXd act(1, b * n);
  for (int k = 0; k < b * n; ++k) act(0, k) = k % n;
  const Eigen::MatrixXd q = net.Evaluate(obs, act, n);
  const ParamList<double> params = net.Params();
  for (int k = 0; k < b * n; ++k) {
    const double naive = NaiveQ(params, 1, 8, obs.col(k / n), act.col(k), /*discrete=*/true);
    CHECK(q(0, k) == Approx(naive).epsilon(1e-12).margin(1e-12));
  }
  act(0, 1) = 4;
  CHECK_THROWS(net.Evaluate(obs, act, n));
}

TEST_CASE("Q network gradients match central differences for every parameter") {
  ConfigureEigenForReproducibility();
  core::Rng rng(13);
  for (const bool discrete : {false, true}) {
    INFO((discrete ? "discrete, conv body" : "continuous, MLP body"));
    QNetwork<double> net(discrete ? DiscreteSpec() : ContinuousSpec());
    net.Init(rng);
    // non-trivial LayerNorm parameters so that their gradient paths are exercised
    ParamList<double> params = net.Params();
    const size_t ln = params.size() - 6;  // LayerNorm gain, bias, hidden w, b, head w, b
    params[ln].Value() = RandomMatrix(8, 1, rng, 0.5, 1.5).reshaped();
    params[ln + 1].Value() = RandomMatrix(8, 1, rng).reshaped();
    const int b = 3, n = 4;  // the state part is shared by n > 1 samples
    const int obs_size = discrete ? 50 : 5;
    const Eigen::MatrixXd obs = RandomMatrix(obs_size, b, rng);
    Eigen::MatrixXd act = RandomMatrix(discrete ? 1 : 3, b * n, rng, -2.0, 2.0);
    if (discrete) {
      for (int k = 0; k < b * n; ++k) act(0, k) = (k * 7 + 1) % 4;
    }
    const Eigen::MatrixXd target = RandomMatrix(1, b * n, rng);
    // L = ½ Σ (q - target)², dL/dq = q - target
    auto loss = [&] { return 0.5 * (net.Evaluate(obs, act, n) - target).squaredNorm(); };
    const Eigen::MatrixXd dq = net.Forward(obs, act, n) - target;
    net.Backward(dq);
    CHECK(WorstBlockError(params, loss) < 1e-6);
  }
}

TEST_CASE("The gated injection's gradients match central differences block by block") {
  ConfigureEigenForReproducibility();
  core::Rng rng(16);
  for (const bool discrete : {false, true}) {
    INFO((discrete ? "discrete" : "continuous"));
    QNetworkSpec spec = discrete ? DiscreteSpec() : ContinuousSpec();
    spec.body = BodySpec::Mlp(/*obs_size=*/5, {6});
    QNetwork<double> net(spec);
    net.Init(rng);
    ParamList<double> params = net.Params();
    // the last blocks: LayerNorm gain and bias, hidden w and b, head w and b
    const size_t ln = params.size() - 6;
    params[ln].Value() = RandomMatrix(8, 1, rng, 0.5, 1.5).reshaped();
    params[ln + 1].Value() = RandomMatrix(8, 1, rng).reshaped();
    const int b = 2, n = 5;
    const Eigen::MatrixXd obs = RandomMatrix(5, b, rng);
    Eigen::MatrixXd act = RandomMatrix(discrete ? 1 : 3, b * n, rng, -2.0, 2.0);
    if (discrete) {
      for (int k = 0; k < b * n; ++k) act(0, k) = k % 4;
    }
    const Eigen::MatrixXd r = RandomMatrix(1, b * n, rng);
    auto loss = [&] { return (net.Evaluate(obs, act, n).array() * r.array()).sum(); };
    net.Forward(obs, act, n);
    net.Backward(r);
    // the blocks between body and LayerNorm: state W, b, embed W (and embed b if continuous)
    const size_t first = ln - (discrete ? 3 : 4);
    const char* names[6] = {"state W", "state b", "embed W", "embed b", "ln gain", "ln bias"};
    for (size_t i = first; i < ln + 2; ++i) {
      const int name = static_cast<int>(i - first) + (discrete && i >= first + 3 ? 1 : 0);
      INFO(names[name]);
      CHECK(WorstBlockError({params[i]}, loss) < 1e-6);
    }
  }
}

TEST_CASE("Q network initialization: value head within 1e-6, seeded and reproducible") {
  ConfigureEigenForReproducibility();
  QNetworkSpec spec;
  spec.body = BodySpec::Mlp(/*obs_size=*/11, {256, 256});
  spec.action_dim = 3;
  QNetwork<float> a(spec), b(spec), c(spec);
  core::Rng r1(5), r2(5), r3(6);
  a.Init(r1);
  b.Init(r2);
  c.Init(r3);
  CHECK(a.ParameterHash() == b.ParameterHash());
  CHECK(a.ParameterHash() != c.ParameterHash());
  const ParamList<float> p = a.Params();
  const auto head = p[p.size() - 2].Value();
  CHECK(head.size() == 256);
  CHECK(head.cwiseAbs().maxCoeff() <= 1e-6f);
  CHECK(head.cwiseAbs().maxCoeff() > 0.0f);
  // Glorot limit of the 256 × 256 hidden layer
  CHECK(p[p.size() - 4].Value().cwiseAbs().maxCoeff() <= std::sqrt(6.0f / 512.0f));
  CHECK(a.ParametersFinite());
}

TEST_CASE("Q network save, load and target sync reproduce parameters and outputs bit for bit") {
  ConfigureEigenForReproducibility();
  core::Rng rng(14);
  QNetworkSpec spec = ContinuousSpec();
  spec.head_init = 1e-6;
  QNetwork<float> net(spec), loaded(spec), target(spec);
  net.Init(rng);
  loaded.Init(rng);
  target.Init(rng);
  core::Writer out;
  net.Save(out);
  core::Reader in(out.bytes(), "test");
  loaded.Load(in);
  CHECK(in.AtEnd());
  target.CopyParamsFrom(net);
  CHECK(loaded.ParameterHash() == net.ParameterHash());
  CHECK(target.ParameterHash() == net.ParameterHash());
  const Eigen::MatrixXf obs = RandomMatrix(5, 6, rng).cast<float>();
  const Eigen::MatrixXf act = RandomMatrix(3, 12, rng).cast<float>();
  const Eigen::MatrixXf q1 = net.Evaluate(obs, act, 2);
  const Eigen::MatrixXf q2 = loaded.Evaluate(obs, act, 2);
  const Eigen::MatrixXf q3 = target.Evaluate(obs, act, 2);
  CHECK(std::memcmp(q1.data(), q2.data(), q1.size() * sizeof(float)) == 0);
  CHECK(std::memcmp(q1.data(), q3.data(), q1.size() * sizeof(float)) == 0);
  // a second evaluation on the same workspaces gives the same bits
  const Eigen::MatrixXf again = net.Evaluate(obs, act, 2);
  CHECK(std::memcmp(q1.data(), again.data(), q1.size() * sizeof(float)) == 0);
}

TEST_CASE("Policy network gradients match central differences, learned log-std included") {
  ConfigureEigenForReproducibility();
  core::Rng rng(15);
  PolicySpec spec{BodySpec::Mlp(/*obs_size=*/4, {6, 5}), /*out_size=*/2, /*head_init=*/0.5,
                  /*learned_log_std=*/true};
  PolicyNetwork<double> policy(spec);
  policy.Init(rng);
  const Eigen::MatrixXd obs = RandomMatrix(4, 5, rng), r = RandomMatrix(2, 5, rng);
  auto loss = [&] {
    return (policy.Forward(obs).array() * r.array()).sum() + 0.7 * policy.log_std().sum();
  };
  policy.Forward(obs);
  policy.Backward(r);
  policy.mutable_dlog_std().setConstant(0.7);
  const ParamList<double> params = policy.Params();
  CHECK(params.size() == 7);
  CHECK(WorstBlockError(params, loss) < 1e-6);
  CHECK(params[4].Value().cwiseAbs().maxCoeff() <= 0.5);
}

}  // namespace
}  // namespace qwr::nn
