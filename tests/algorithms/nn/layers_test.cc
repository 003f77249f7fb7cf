// Gradient checks of every layer, in double, plus the convolution against a direct loop.
#include <catch2/catch.hpp>
#include <cstring>
#include <limits>

#include "algorithms/nn/activation.h"
#include "algorithms/nn/conv2d.h"
#include "algorithms/nn/dense.h"
#include "algorithms/nn/layer_norm.h"
#include "algorithms/nn/mlp.h"
#include "tests/algorithms/nn/grad_check.h"

namespace qwr::nn {
namespace {

using testing::NumericGradient;
using testing::RandomMatrix;
using testing::RelativeError;
using testing::WorstBlockError;

// L = Σ R ⊙ y for a fixed random R, whose gradient with respect to y is R.
double Weighted(const Eigen::MatrixXd& y, const Eigen::MatrixXd& r) {
  return (y.array() * r.array()).sum();
}

TEST_CASE("Dense gradients match central differences") {
  ConfigureEigenForReproducibility();
  core::Rng rng(1);
  Dense<double> dense(/*in=*/5, /*out=*/4);
  dense.Init(InitScheme::kGlorotUniform, rng);
  dense.b() = RandomMatrix(4, 1, rng);
  Eigen::MatrixXd x = RandomMatrix(5, 7, rng), r = RandomMatrix(4, 7, rng);
  auto loss = [&] { return Weighted(dense.Forward(x), r); };
  dense.Forward(x);
  const Eigen::MatrixXd dx = dense.Backward(x, r);
  ParamList<double> params;
  dense.AppendParams(params);
  CHECK(WorstBlockError(params, loss) < 1e-6);
  const Eigen::VectorXd numeric = NumericGradient(x.data(), x.size(), loss);
  CHECK(RelativeError(dx.reshaped(), numeric) < 1e-6);
}

TEST_CASE("ReLU and tanh input gradients match central differences") {
  core::Rng rng(2);
  for (ActivationKind kind : {ActivationKind::kRelu, ActivationKind::kTanh}) {
    Activation<double> act(kind);
    Eigen::MatrixXd x = RandomMatrix(6, 5, rng, -2.0, 2.0), r = RandomMatrix(6, 5, rng);
    auto loss = [&] { return Weighted(act.Forward(x), r); };
    act.Forward(x);
    const Eigen::MatrixXd dx = act.Backward(r);
    const Eigen::VectorXd numeric = NumericGradient(x.data(), x.size(), loss);
    INFO(ActivationName(kind));
    CHECK(RelativeError(dx.reshaped(), numeric) < 1e-6);
  }
}

TEST_CASE("ReLU and tanh compute their definitions") {
  Eigen::MatrixXd x(1, 3);
  x << -0.5, 0.0, 2.0;
  Relu<double> relu;
  Tanh<double> tanh_layer;
  const Eigen::MatrixXd r = relu.Forward(x), t = tanh_layer.Forward(x);
  CHECK(r(0, 0) == 0.0);
  CHECK(r(0, 2) == 2.0);
  CHECK(t(0, 2) == Approx(std::tanh(2.0)).epsilon(1e-15));
}

TEST_CASE("LayerNorm normalizes each column and its gradients match central differences") {
  ConfigureEigenForReproducibility();
  core::Rng rng(3);
  LayerNorm<double> norm(/*dim=*/6);
  norm.gain() = RandomMatrix(6, 1, rng, 0.5, 1.5);
  norm.bias() = RandomMatrix(6, 1, rng);
  Eigen::MatrixXd x = RandomMatrix(6, 4, rng, -3.0, 3.0), r = RandomMatrix(6, 4, rng);
  // with gain 1 and bias 0 every column has mean 0 and variance var / (var + eps)
  LayerNorm<double> plain(/*dim=*/6);
  const Eigen::MatrixXd y = plain.Forward(x);
  for (int k = 0; k < 4; ++k) {
    const double mean = x.col(k).mean();
    const double var = (x.col(k).array() - mean).square().mean();
    CHECK(std::abs(y.col(k).mean()) < 1e-12);
    CHECK(y.col(k).array().square().mean() == Approx(var / (var + 1e-6)).epsilon(1e-12));
  }
  auto loss = [&] { return Weighted(norm.Forward(x), r); };
  norm.Forward(x);
  const Eigen::MatrixXd dx = norm.Backward(r);
  ParamList<double> params;
  norm.AppendParams(params);
  CHECK(WorstBlockError(params, loss) < 1e-6);
  const Eigen::VectorXd numeric = NumericGradient(x.data(), x.size(), loss);
  CHECK(RelativeError(dx.reshaped(), numeric) < 1e-6);
}

// A direct convolution, written independently of im2col.
Eigen::MatrixXd DirectConv(const Eigen::MatrixXd& x, const Eigen::MatrixXd& w,
                           const Eigen::VectorXd& b, int c_in, int h, int wd, ConvSpec s) {
  const int oh = (h - s.kernel) / s.stride + 1, ow = (wd - s.kernel) / s.stride + 1;
  Eigen::MatrixXd y(s.filters * oh * ow, x.cols());
  for (int n = 0; n < x.cols(); ++n) {
    for (int f = 0; f < s.filters; ++f) {
      for (int oy = 0; oy < oh; ++oy) {
        for (int ox = 0; ox < ow; ++ox) {
          double sum = b(f);
          for (int c = 0; c < c_in; ++c) {
            for (int ky = 0; ky < s.kernel; ++ky) {
              for (int kx = 0; kx < s.kernel; ++kx) {
                const int iy = oy * s.stride + ky, ix = ox * s.stride + kx;
                sum += w(f, (c * s.kernel + ky) * s.kernel + kx) * x(c * h * wd + iy * wd + ix, n);
              }
            }
          }
          y(f * oh * ow + oy * ow + ox, n) = sum;
        }
      }
    }
  }
  return y;
}

TEST_CASE("Conv2D equals a direct convolution and its gradients match central differences") {
  ConfigureEigenForReproducibility();
  core::Rng rng(4);
  struct Case {
    int c, h, w;
    ConvSpec spec;
  };
  // MinAtar's 3×3 stride 1, and a strided case shaped like the Mnih net's second layer
  for (const Case& tc : {Case{2, 6, 5, {3, 3, 1}}, Case{2, 9, 9, {2, 4, 2}}}) {
    Conv2D<double> conv(tc.c, tc.h, tc.w, tc.spec);
    conv.Init(InitScheme::kHeUniform, rng);
    conv.b() = RandomMatrix(tc.spec.filters, 1, rng);
    Eigen::MatrixXd x = RandomMatrix(tc.c * tc.h * tc.w, 3, rng);
    const Eigen::MatrixXd y = conv.Forward(x);
    const Eigen::MatrixXd direct = DirectConv(x, conv.w(), conv.b(), tc.c, tc.h, tc.w, tc.spec);
    REQUIRE(y.rows() == conv.out_size());
    CHECK((y - direct).cwiseAbs().maxCoeff() < 1e-12);

    const Eigen::MatrixXd r = RandomMatrix(conv.out_size(), 3, rng);
    auto loss = [&] { return Weighted(conv.Forward(x), r); };
    conv.Forward(x);
    const Eigen::MatrixXd dx = conv.Backward(r);
    ParamList<double> params;
    conv.AppendParams(params);
    CHECK(WorstBlockError(params, loss) < 1e-6);
    const Eigen::VectorXd numeric = NumericGradient(x.data(), x.size(), loss);
    CHECK(RelativeError(dx.reshaped(), numeric) < 1e-6);
  }
}

TEST_CASE("Conv2D output sizes follow valid padding for the MinAtar and Mnih 2013 nets") {
  Conv2D<float> minatar(/*channels=*/4, /*height=*/10, /*width=*/10, {16, 3, 1});
  CHECK(minatar.out_size() == 16 * 8 * 8);
  Conv2D<float> mnih1(/*channels=*/4, /*height=*/84, /*width=*/84, {16, 8, 4});
  CHECK(mnih1.out_h() == 20);
  Conv2D<float> mnih2(/*channels=*/16, /*height=*/20, /*width=*/20, {32, 4, 2});
  CHECK(mnih2.out_h() == 9);
}

TEST_CASE("A conv body and an MLP have gradients matching central differences") {
  ConfigureEigenForReproducibility();
  core::Rng rng(5);
  BodySpec conv_spec{{2, 6, 6}, {{3, 3, 1}, {2, 2, 2}}, {5, 4}, ActivationKind::kRelu};
  Body<double> conv_body(conv_spec);
  conv_body.Init(InitScheme::kGlorotUniform, rng);
  Mlp<double> mlp({3, 6, 2}, ActivationKind::kTanh, /*activate_last=*/false);
  mlp.Init(InitScheme::kGlorotUniform, rng);
  {
    Eigen::MatrixXd x = RandomMatrix(conv_body.in_size(), 4, rng);
    const Eigen::MatrixXd r = RandomMatrix(conv_body.out_size(), 4, rng);
    auto loss = [&] { return Weighted(conv_body.Forward(x), r); };
    conv_body.Forward(x);
    const Eigen::MatrixXd dx = conv_body.Backward(x, r, /*need_dx=*/true);
    ParamList<double> params;
    conv_body.AppendParams(params);
    CHECK(params.size() == 8);
    CHECK(WorstBlockError(params, loss) < 1e-6);
    CHECK(RelativeError(dx.reshaped(), NumericGradient(x.data(), x.size(), loss)) < 1e-6);
  }
  {
    Eigen::MatrixXd x = RandomMatrix(3, 4, rng);
    const Eigen::MatrixXd r = RandomMatrix(2, 4, rng);
    auto loss = [&] { return Weighted(mlp.Forward(x), r); };
    mlp.Forward(x);
    const Eigen::MatrixXd dx = mlp.Backward(x, r);
    ParamList<double> params;
    mlp.AppendParams(params);
    CHECK(WorstBlockError(params, loss) < 1e-6);
    CHECK(RelativeError(dx.reshaped(), NumericGradient(x.data(), x.size(), loss)) < 1e-6);
  }
}

TEST_CASE("Parameter save and load round-trip bit for bit and the hash sees every bit") {
  core::Rng rng(6);
  Mlp<float> a({4, 8, 3}, ActivationKind::kRelu, /*activate_last=*/false);
  Mlp<float> b({4, 8, 3}, ActivationKind::kRelu, /*activate_last=*/false);
  a.Init(InitScheme::kGlorotUniform, rng);
  b.Init(InitScheme::kGlorotUniform, rng);
  ParamList<float> pa, pb;
  a.AppendParams(pa);
  b.AppendParams(pb);
  CHECK(HashParams(pa) != HashParams(pb));
  core::Writer out;
  SaveParams(out, pa);
  core::Reader in(out.bytes(), "test");
  LoadParams(in, pb);
  CHECK(in.AtEnd());
  CHECK(HashParams(pa) == HashParams(pb));
  for (size_t i = 0; i < pa.size(); ++i) {
    CHECK(std::memcmp(pa[i].value, pb[i].value, pa[i].size * sizeof(float)) == 0);
  }
  // flipping the lowest mantissa bit of one weight changes the hash
  uint32_t bits;
  std::memcpy(&bits, pb[2].value, 4);
  bits ^= 1u;
  std::memcpy(pb[2].value, &bits, 4);
  CHECK(HashParams(pa) != HashParams(pb));
  CHECK(ParamsFinite(pb));
  pb[1].value[0] = std::numeric_limits<float>::quiet_NaN();
  CHECK_FALSE(ParamsFinite(pb));
  // a mismatched network fails loudly
  Mlp<float> other({4, 9, 3}, ActivationKind::kRelu, /*activate_last=*/false);
  ParamList<float> po;
  other.AppendParams(po);
  core::Reader bad(out.bytes(), "test");
  CHECK_THROWS(LoadParams(bad, po));
}

}  // namespace
}  // namespace qwr::nn

namespace qwr::nn {
namespace {

TEST_CASE("ConfigureEigenForReproducibility pins Eigen's cache sizes") {
  ConfigureEigenForReproducibility();
  CHECK(Eigen::l1CacheSize() == 32 * 1024);
  CHECK(Eigen::l2CacheSize() == 256 * 1024);
  CHECK(Eigen::l3CacheSize() == 2 * 1024 * 1024);
}

}  // namespace
}  // namespace qwr::nn
