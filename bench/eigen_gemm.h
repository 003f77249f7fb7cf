// The reference product of the step benchmarks: C = A·B in fp32 on operands drawn from one
// fixed stream, timed by Google Benchmark, through Eigen or through any other product
// (header-only: each benchmark binary is one source file).
#ifndef QWR_BENCH_EIGEN_GEMM_H_
#define QWR_BENCH_EIGEN_GEMM_H_

#include <benchmark/benchmark.h>

#include "algorithms/nn/tensor.h"
#include "core/rng.h"

namespace qwr::bench_common {

// Times product(a, b, c), c = a · b with a (m × k) and b (k × n), over the benchmark's
// iterations; returns the FLOPs of one product.
template <typename Product>
double TimeGemm(benchmark::State& state, int m, int k, int n, Product product) {
  core::Rng rng(/*seed=*/3);
  nn::Mat<float> a(m, k), b(k, n), c(m, n);
  for (Eigen::Index i = 0; i < a.size(); ++i) a.data()[i] = static_cast<float>(rng.Normal());
  for (Eigen::Index i = 0; i < b.size(); ++i) b.data()[i] = static_cast<float>(rng.Normal());
  for (auto _ : state) {
    product(a, b, c);
    benchmark::DoNotOptimize(c.data());
    benchmark::ClobberMemory();
  }
  return 2.0 * m * n * k;
}

// TimeGemm with Eigen's own product
inline double TimeEigenGemm(benchmark::State& state, int m, int k, int n) {
  return TimeGemm(state, m, k, n,
                  [](const nn::Mat<float>& a, const nn::Mat<float>& b, nn::Mat<float>& c) {
                    c.noalias() = a * b;
                  });
}

}  // namespace qwr::bench_common

#endif  // QWR_BENCH_EIGEN_GEMM_H_
