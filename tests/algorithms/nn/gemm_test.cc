// The networks' matrix products (algorithms/nn/gemm.h) against a double-precision triple loop
// written here, the per-block epilogue contract, bf16 rounding against hand-worked bit
// patterns, and the bf16 product against the exact product of the rounded operands.
#include "algorithms/nn/gemm.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <tuple>
#include <vector>

#include "core/rng.h"

namespace qwr::nn {
namespace {

Mat<float> Random(Eigen::Index rows, Eigen::Index cols, uint64_t seed) {
  core::Rng rng(seed);
  Mat<float> m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = static_cast<float>(rng.Normal());
  return m;
}

// op(A) op(B) in double by definition, and Σ |op(A)||op(B)| for the rounding bound
void Reference(const Mat<float>& a, bool ta, const Mat<float>& b, bool tb, Mat<double>& c,
               Mat<double>& bound) {
  const Eigen::Index m = ta ? a.cols() : a.rows(), k = ta ? a.rows() : a.cols();
  const Eigen::Index n = tb ? b.rows() : b.cols();
  c.setZero(m, n);
  bound.setZero(m, n);
  for (Eigen::Index i = 0; i < m; ++i) {
    for (Eigen::Index j = 0; j < n; ++j) {
      for (Eigen::Index p = 0; p < k; ++p) {
        const double x = ta ? a(p, i) : a(i, p), y = tb ? b(j, p) : b(p, j);
        c(i, j) += x * y;
        bound(i, j) += std::abs(x * y);
      }
    }
  }
}

// records the column ranges it is called with and checks each block's values on arrival
class Recorder final : public ColumnEpilogue<float> {
 public:
  Recorder(const Mat<float>& c, const Mat<double>& want, const Mat<double>& bound)
      : c_(c), want_(want), bound_(bound) {}
  void operator()(Eigen::Index begin, Eigen::Index end) override {
    ranges.push_back({begin, end});
    for (Eigen::Index j = begin; j < end; ++j) {
      for (Eigen::Index i = 0; i < c_.rows(); ++i) {
        if (std::abs(c_(i, j) - want_(i, j)) > 1e-5 * bound_(i, j) + 1e-30) ++wrong;
      }
    }
  }
  std::vector<std::pair<Eigen::Index, Eigen::Index>> ranges;
  int wrong = 0;

 private:
  const Mat<float>& c_;
  const Mat<double>& want_;
  const Mat<double>& bound_;
};

TEST_CASE("MatMul matches the triple loop for every transpose, accumulation and odd shapes") {
  struct Case {
    int m, k, n;
    bool ta, tb;
  };
  // 150 and 200 columns are not multiples of the column block; 3 rows and 2 columns go to
  // the matrix-vector path
  const Case cases[] = {{37, 19, 150, false, false}, {37, 19, 150, true, false},
                        {37, 19, 150, false, true},  {64, 256, 200, false, false},
                        {3, 8, 70, false, false},    {16, 5, 2, false, true},
                        {24, 6, 130, false, false},  {17, 33, 65, true, false}};
  for (const Case& t : cases) {
    CAPTURE(t.m, t.k, t.n, t.ta, t.tb);
    const Mat<float> a = t.ta ? Random(t.k, t.m, 1) : Random(t.m, t.k, 1);
    const Mat<float> b = t.tb ? Random(t.n, t.k, 2) : Random(t.k, t.n, 2);
    Mat<double> want, bound;
    Reference(a, t.ta, b, t.tb, want, bound);
    Mat<float> c(t.m, t.n);
    Recorder epilogue(c, want, bound);
    MatMul<float>(a, t.ta, b, t.tb, c, /*accumulate=*/false, &epilogue);
    int wrong = 0;
    for (Eigen::Index i = 0; i < c.size(); ++i) {
      if (std::abs(c.data()[i] - want.data()[i]) > 1e-5 * bound.data()[i]) ++wrong;
    }
    CHECK(wrong == 0);
    // the epilogue saw every column once, in order, each block already final
    CHECK(epilogue.wrong == 0);
    REQUIRE(!epilogue.ranges.empty());
    CHECK(epilogue.ranges.front().first == 0);
    CHECK(epilogue.ranges.back().second == t.n);
    for (size_t r = 1; r < epilogue.ranges.size(); ++r) {
      CHECK(epilogue.ranges[r].first == epilogue.ranges[r - 1].second);
    }
    // accumulate adds the product to what C holds
    const Mat<float> before = Random(t.m, t.n, 3);
    Mat<float> acc = before;
    MatMul<float>(a, t.ta, b, t.tb, acc, /*accumulate=*/true);
    wrong = 0;
    for (Eigen::Index i = 0; i < acc.size(); ++i) {
      const double expect = want.data()[i] + before.data()[i];
      if (std::abs(acc.data()[i] - expect) > 1e-5 * (bound.data()[i] + 1)) ++wrong;
    }
    CHECK(wrong == 0);
  }
}

TEST_CASE("MatMul refuses shapes that do not match") {
  const Mat<float> a = Random(4, 5, 1), b = Random(6, 7, 2);
  Mat<float> c(4, 7);
  CHECK_THROWS_WITH(MatMul<float>(a, false, b, false, c), Catch::Contains("4x5 times 6x7"));
}

TEST_CASE("MatMul in double is Eigen's product") {
  Mat<double> a = Random(9, 4, 1).cast<double>(), b = Random(4, 11, 2).cast<double>();
  Mat<double> c(9, 11);
  MatMul<double>(a, false, b, false, c);
  CHECK((c - a * b).cwiseAbs().maxCoeff() == 0.0);
}

TEST_CASE("bf16 rounding: nearest, ties to even, NaN kept, exact round trip of bf16 values") {
  auto bits = [](float x) { return ToBf16(x); };
  CHECK(bits(1.0f) == 0x3F80);
  CHECK(bits(-2.0f) == 0xC000);
  // 1 + 2^-8 lies halfway between bf16 1 (0x3F80) and 1 + 2^-7 (0x3F81): to the even one
  CHECK(bits(1.0f + std::ldexp(1.0f, -8)) == 0x3F80);
  // 1 + 3·2^-8 is halfway between 0x3F81 and 0x3F82: to the even one, up
  CHECK(bits(1.0f + 3 * std::ldexp(1.0f, -8)) == 0x3F82);
  // just above halfway rounds up
  CHECK(bits(1.0f + std::ldexp(1.0f, -8) + std::ldexp(1.0f, -20)) == 0x3F81);
  CHECK(std::isnan(FromBf16(bits(std::nanf("")))));
  CHECK(FromBf16(0x3F81) == 1.0f + std::ldexp(1.0f, -7));
  for (uint16_t v : {uint16_t{0x3F80}, uint16_t{0x4049}, uint16_t{0xBE00}, uint16_t{0x0000}}) {
    CHECK(ToBf16(FromBf16(v)) == v);
  }
}

TEST_CASE("The bf16 product is the fp32-accumulated product of the rounded operands") {
  if (!HaveBf16Gemm()) {
    const Mat<float> w = Random(8, 8, 1);
    Bf16Weights packed;
    packed.Pack(w);
    Bf16Activations x;
    x.Pack(w);
    Mat<float> c(8, 8);
    CHECK_THROWS_WITH(MatMulBf16(packed, x, c), Catch::Contains("libxsmm"));
    return;
  }
  // k = 17 is odd (the padding pair), 150 columns not a multiple of the block
  for (const auto& [m, k, n] : {std::tuple{256, 17, 150}, std::tuple{64, 256, 256}}) {
    CAPTURE(m, k, n);
    const Mat<float> w = Random(m, k, 4), x = Random(k, n, 5);
    Mat<float> wr = w.unaryExpr([](float v) { return FromBf16(ToBf16(v)); });
    Mat<float> xr = x.unaryExpr([](float v) { return FromBf16(ToBf16(v)); });
    Mat<double> want, bound;
    Reference(wr, false, xr, false, want, bound);
    Bf16Weights packed_w;
    packed_w.Pack(w);
    Bf16Activations packed_x;
    packed_x.Pack(x);
    Mat<float> c(m, n);
    MatMulBf16(packed_w, packed_x, c);
    int wrong = 0;
    for (Eigen::Index i = 0; i < c.size(); ++i) {
      if (std::abs(c.data()[i] - want.data()[i]) > 1e-5 * bound.data()[i]) ++wrong;
    }
    CHECK(wrong == 0);
    // and it differs from the fp32 product by bf16's rounding, no more: |Δ| ≤ 2·2^-9 Σ|w||x|
    Mat<double> exact, exact_bound;
    Reference(w, false, x, false, exact, exact_bound);
    wrong = 0;
    for (Eigen::Index i = 0; i < c.size(); ++i) {
      if (std::abs(c.data()[i] - exact.data()[i]) > 2 * std::ldexp(1.0, -9) * exact_bound.data()[i])
        ++wrong;
    }
    CHECK(wrong == 0);
  }
}

TEST_CASE("The backend names itself") {
  const GemmBackendInfo info = GemmBackend();
  CHECK((info.name == "libxsmm" || info.name == "eigen"));
  CHECK(!info.version.empty());
  CHECK(!info.kernel.empty());
  CHECK(info.threads == 1);
  CHECK(GemmBackendString().find(info.name + " " + info.version) == 0);
  CHECK(HaveBf16Gemm() == (info.name == "libxsmm"));
}

}  // namespace
}  // namespace qwr::nn
