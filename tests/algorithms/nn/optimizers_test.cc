// Adam and SGD against updates computed by hand from their formulas, clipping, and exact state
// round trips.
#include "algorithms/nn/optimizers.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>

namespace qwr::nn {
namespace {

// Two parameter blocks (sizes 2 and 1) with gradient buffers.
struct Tiny {
  Eigen::VectorXd w = Eigen::Vector2d(1.0, -2.0), dw = Eigen::VectorXd::Zero(2);
  Eigen::VectorXd b = Eigen::VectorXd::Constant(1, 0.5), db = Eigen::VectorXd::Zero(1);
  ParamList<double> Params() { return {ViewOf<double>(w, dw), ViewOf<double>(b, db)}; }
  void SetGrad(double g0, double g1, double g2) {
    dw << g0, g1;
    db << g2;
  }
};

TEST_CASE("Adam takes the hand-computed steps, with and without clipping") {
  for (const double clip : {0.0, 1.0}) {
    INFO("clip " << clip);
    Tiny t;
    Adam<double> adam(t.Params(), AdamOptions{.learning_rate = 0.1, .clip_norm = clip});
    // by hand: every coordinate is its own scalar Adam
    double w[3] = {1.0, -2.0, 0.5}, m[3] = {0, 0, 0}, v[3] = {0, 0, 0};
    const double grads[2][3] = {{3.0, -4.0, 12.0}, {0.1, 0.2, -0.2}};
    for (int step = 1; step <= 2; ++step) {
      const double* g = grads[step - 1];
      const double norm = std::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
      const double scale = (clip > 0 && norm > clip) ? clip / norm : 1.0;
      for (int i = 0; i < 3; ++i) {
        const double gi = g[i] * scale;
        m[i] = 0.9 * m[i] + 0.1 * gi;
        v[i] = 0.999 * v[i] + 0.001 * gi * gi;
        const double mhat = m[i] / (1 - std::pow(0.9, step));
        const double vhat = v[i] / (1 - std::pow(0.999, step));
        w[i] -= 0.1 * mhat / (std::sqrt(vhat) + 1e-5);
      }
      t.SetGrad(g[0], g[1], g[2]);
      CHECK(adam.Step() == Approx(norm).epsilon(1e-15));
      CHECK(t.w(0) == Approx(w[0]).epsilon(1e-13));
      CHECK(t.w(1) == Approx(w[1]).epsilon(1e-13));
      CHECK(t.b(0) == Approx(w[2]).epsilon(1e-13));
    }
    CHECK(adam.steps() == 2);
  }
}

TEST_CASE("Global-norm clipping scales the whole gradient to the clip norm") {
  // ‖(3, -4, 12)‖ = 13
  CHECK(ClipScale(13.0, 50.0) == 1.0);
  CHECK(ClipScale(13.0, 6.5) == 0.5);
  CHECK(ClipScale(13.0, 0.0) == 1.0);
  Tiny t;
  Sgd<double> sgd(t.Params(), SgdOptions{.learning_rate = 1.0, .momentum = 0.0, .clip_norm = 6.5});
  t.SetGrad(3.0, -4.0, 12.0);
  sgd.Step();
  CHECK(t.w(0) == Approx(1.0 - 1.5).epsilon(1e-15));
  CHECK(t.w(1) == Approx(-2.0 + 2.0).margin(1e-15));
  CHECK(t.b(0) == Approx(0.5 - 6.0).epsilon(1e-15));
}

TEST_CASE("SGD with momentum takes the hand-computed steps") {
  Tiny t;
  Sgd<double> sgd(t.Params(), SgdOptions{.learning_rate = 0.1, .momentum = 0.9});
  // u1 = g1, w1 = w0 - 0.1 g1; u2 = 0.9 g1 + g2, w2 = w1 - 0.1 u2
  t.SetGrad(1.0, 2.0, -1.0);
  sgd.Step();
  t.SetGrad(0.5, 0.0, 1.0);
  sgd.Step();
  CHECK(t.w(0) == Approx(1.0 - 0.1 * 1.0 - 0.1 * (0.9 * 1.0 + 0.5)).epsilon(1e-15));
  CHECK(t.w(1) == Approx(-2.0 - 0.1 * 2.0 - 0.1 * (0.9 * 2.0)).epsilon(1e-15));
  CHECK(t.b(0) == Approx(0.5 + 0.1 - 0.1 * (-0.9 + 1.0)).epsilon(1e-15));
}

TEST_CASE("Optimizer state round-trips exactly: a resumed run continues bit for bit") {
  Tiny a, b;
  Adam<double> adam_a(a.Params(), AdamOptions{.learning_rate = 0.01, .clip_norm = 2.0});
  Sgd<double> sgd_a(a.Params(), SgdOptions{});
  for (int i = 0; i < 3; ++i) {
    a.SetGrad(1.0 + i, -0.5 * i, 0.25);
    adam_a.Step();
    sgd_a.Step();
  }
  core::Writer out;
  adam_a.Save(out);
  sgd_a.Save(out);
  b.w = a.w;
  b.b = a.b;
  Adam<double> adam_b(b.Params(), AdamOptions{.learning_rate = 0.01, .clip_norm = 2.0});
  Sgd<double> sgd_b(b.Params(), SgdOptions{});
  core::Reader in(out.bytes(), "test");
  adam_b.Load(in);
  sgd_b.Load(in);
  CHECK(in.AtEnd());
  CHECK(adam_b.steps() == 3);
  for (Tiny* t : {&a, &b}) t->SetGrad(0.3, 0.7, -2.0);
  adam_a.Step();
  sgd_a.Step();
  adam_b.Step();
  sgd_b.Step();
  CHECK(std::memcmp(a.w.data(), b.w.data(), 2 * sizeof(double)) == 0);
  CHECK(std::memcmp(a.b.data(), b.b.data(), sizeof(double)) == 0);
}

}  // namespace
}  // namespace qwr::nn
