// The raw single-thread float GEMM of every candidate backend on the products of a paper-preset
// critic and actor step (H = 256, B = 256, n = 8, T = 3), in one binary so that their ratios are
// measured in the same process:
//
//   BM_RawGemm/<backend>/<shape>
//
// backends: eigen (this build's ISA flags, the networks' pinned cache sizes), openblas
// (cblas_sgemm; its kernel is the one OpenBLAS picked at load time, see the label), blis
// (bli_sgemm), dnnl (oneDNN fp32 matmul primitive), dnnl_bf16 (oneDNN matmul with bf16 operands
// and fp32 accumulation and output; operands converted once, outside the timing), libxsmm (fp32
// JIT kernel per block of 64 columns). A backend whose library was not found at configure time
// is not compiled in.
//
// shapes, column-major C (m × n) = op(A) (m × k) · op(B) (k × n), 2·m·n·k FLOP each:
//   fwd_256x256x6144   hidden layer of the target network on B·T·n = 6144 action columns
//   fwd_256x256x2048   hidden layer in the actor step on B·n = 2048 columns
//   fwd_256x376x768    Humanoid's first body layer on B·T = 768 next states
//   dW_256x256x256     dW = dY Xᵀ of an H × H layer over B = 256 columns (NT)
//   dX_256x256x256     dX = Wᵀ dY of an H × H layer (TN)
//   dW_256x376x256     dW of Humanoid's first body layer (NT)
#include <benchmark/benchmark.h>

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "algorithms/nn/gemm.h"
#include "algorithms/nn/tensor.h"
#include "core/rng.h"

#if QWR_BENCH_HAVE_OPENBLAS
#include <cblas.h>
#endif
#if QWR_BENCH_HAVE_BLIS
#include <blis.h>
#endif
#if QWR_BENCH_HAVE_DNNL
#include <omp.h>

#include <oneapi/dnnl/dnnl.hpp>
#endif
#if QWR_BENCH_HAVE_LIBXSMM
#include <libxsmm.h>
#endif

namespace qwr::bench {
namespace {

struct Shape {
  const char* name;
  int m, k, n;
  bool trans_a, trans_b;
};

constexpr Shape kShapes[] = {
    {"fwd_256x256x6144", 256, 256, 6144, false, false},
    {"fwd_256x256x2048", 256, 256, 2048, false, false},
    {"fwd_256x376x768", 256, 376, 768, false, false},
    {"dW_256x256x256", 256, 256, 256, false, true},
    {"dX_256x256x256", 256, 256, 256, true, false},
    {"dW_256x376x256", 256, 256, 376, false, true},
};

// operands in storage order: A is m × k (or k × m when transposed), B is k × n (or n × k)
struct Operands {
  std::vector<float> a, b, c;
  int lda, ldb, ldc;
};

Operands MakeOperands(const Shape& s) {
  Operands o;
  o.lda = s.trans_a ? s.k : s.m;
  o.ldb = s.trans_b ? s.n : s.k;
  o.ldc = s.m;
  o.a.resize(size_t(s.m) * s.k);
  o.b.resize(size_t(s.k) * s.n);
  o.c.assign(size_t(s.m) * s.n, 0.0f);
  core::Rng rng(/*seed=*/3);
  for (float& x : o.a) x = static_cast<float>(rng.Normal());
  for (float& x : o.b) x = static_cast<float>(rng.Normal());
  return o;
}

void SetRate(benchmark::State& state, const Shape& s) {
  const double flops = 2.0 * s.m * s.n * s.k;
  state.counters["GFLOP"] =
      benchmark::Counter(flops * 1e-9 * double(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_Eigen(benchmark::State& state, Shape s) {
  nn::ConfigureEigenForReproducibility();
  Operands o = MakeOperands(s);
  Eigen::Map<nn::Mat<float>> a(o.a.data(), o.lda, s.trans_a ? s.m : s.k);
  Eigen::Map<nn::Mat<float>> b(o.b.data(), o.ldb, s.trans_b ? s.k : s.n);
  Eigen::Map<nn::Mat<float>> c(o.c.data(), s.m, s.n);
  for (auto _ : state) {
    if (s.trans_a) {
      c.noalias() = a.transpose() * b;
    } else if (s.trans_b) {
      c.noalias() = a * b.transpose();
    } else {
      c.noalias() = a * b;
    }
    benchmark::DoNotOptimize(o.c.data());
    benchmark::ClobberMemory();
  }
  SetRate(state, s);
}

// the networks' own entry point (algorithms/nn/gemm.h) with this build's backend
void BM_Qwr(benchmark::State& state, Shape s) {
  Operands o = MakeOperands(s);
  Eigen::Map<const nn::Mat<float>> a(o.a.data(), o.lda, s.trans_a ? s.m : s.k);
  Eigen::Map<const nn::Mat<float>> b(o.b.data(), o.ldb, s.trans_b ? s.k : s.n);
  Eigen::Map<nn::Mat<float>> c(o.c.data(), s.m, s.n);
  for (auto _ : state) {
    nn::MatMul<float>(a, s.trans_a, b, s.trans_b, c);
    benchmark::DoNotOptimize(o.c.data());
    benchmark::ClobberMemory();
  }
  SetRate(state, s);
  state.SetLabel(nn::GemmBackendString());
}

// the networks' bf16 product (weights packed once, activations rounded inside the timing as the
// target network's forward does)
void BM_QwrBf16(benchmark::State& state, Shape s) {
  if (!nn::HaveBf16Gemm() || s.trans_a || s.trans_b) {
    state.SkipWithError("bf16 product: libxsmm build, forward shapes only");
    return;
  }
  Operands o = MakeOperands(s);
  Eigen::Map<const nn::Mat<float>> a(o.a.data(), s.m, s.k);
  Eigen::Map<const nn::Mat<float>> b(o.b.data(), s.k, s.n);
  Eigen::Map<nn::Mat<float>> c(o.c.data(), s.m, s.n);
  nn::Bf16Weights w;
  w.Pack(a);
  nn::Bf16Activations x;
  for (auto _ : state) {
    x.Pack(b);
    nn::MatMulBf16(w, x, c);
    benchmark::DoNotOptimize(o.c.data());
    benchmark::ClobberMemory();
  }
  SetRate(state, s);
  state.SetLabel(nn::GemmBackendString());
}

#if QWR_BENCH_HAVE_OPENBLAS
void BM_OpenBlas(benchmark::State& state, Shape s) {
  openblas_set_num_threads(1);
  Operands o = MakeOperands(s);
  for (auto _ : state) {
    cblas_sgemm(CblasColMajor, s.trans_a ? CblasTrans : CblasNoTrans,
                s.trans_b ? CblasTrans : CblasNoTrans, s.m, s.n, s.k, 1.0f, o.a.data(), o.lda,
                o.b.data(), o.ldb, 0.0f, o.c.data(), o.ldc);
    benchmark::DoNotOptimize(o.c.data());
    benchmark::ClobberMemory();
  }
  SetRate(state, s);
  state.SetLabel(std::string("core=") + openblas_get_corename());
}
#endif

#if QWR_BENCH_HAVE_BLIS
void BM_Blis(benchmark::State& state, Shape s) {
  bli_thread_set_num_threads(1);
  Operands o = MakeOperands(s);
  float one = 1.0f, zero = 0.0f;
  for (auto _ : state) {
    bli_sgemm(s.trans_a ? BLIS_TRANSPOSE : BLIS_NO_TRANSPOSE,
              s.trans_b ? BLIS_TRANSPOSE : BLIS_NO_TRANSPOSE, s.m, s.n, s.k, &one, o.a.data(), 1,
              o.lda, o.b.data(), 1, o.ldb, &zero, o.c.data(), 1, o.ldc);
    benchmark::DoNotOptimize(o.c.data());
    benchmark::ClobberMemory();
  }
  SetRate(state, s);
  state.SetLabel(std::string("arch=") + bli_arch_string(bli_arch_query_id()));
}
#endif

#if QWR_BENCH_HAVE_DNNL
// column-major C = op(A) op(B) as the row-major oneDNN matmul Cᵀ (n × m) = op(B)ᵀ op(A)ᵀ
struct DnnlMatmul {
  dnnl::engine engine{dnnl::engine::kind::cpu, 0};
  dnnl::stream stream{engine};
  dnnl::memory src, wei, dst;
  dnnl::matmul prim;

  DnnlMatmul(const Shape& s, const Operands& o, dnnl::memory::data_type type, void* a, void* b,
             void* c) {
    using dims = dnnl::memory::dims;
    const dims src_strides = s.trans_b ? dims{1, o.ldb} : dims{o.ldb, 1};
    const dims wei_strides = s.trans_a ? dims{1, o.lda} : dims{o.lda, 1};
    dnnl::memory::desc src_md({s.n, s.k}, type, src_strides);
    dnnl::memory::desc wei_md({s.k, s.m}, type, wei_strides);
    dnnl::memory::desc dst_md({s.n, s.m}, dnnl::memory::data_type::f32, dims{o.ldc, 1});
    prim = dnnl::matmul(
        dnnl::matmul::primitive_desc(dnnl::matmul::desc(src_md, wei_md, dst_md), engine));
    src = dnnl::memory(src_md, engine, b);
    wei = dnnl::memory(wei_md, engine, a);
    dst = dnnl::memory(dst_md, engine, c);
  }
  void Run() {
    prim.execute(stream, {{DNNL_ARG_SRC, src}, {DNNL_ARG_WEIGHTS, wei}, {DNNL_ARG_DST, dst}});
    stream.wait();
  }
  std::string Label() const {
    const char* impl = nullptr;
    dnnl_primitive_desc_query(prim.get_primitive_desc(), dnnl_query_impl_info_str, 0, &impl);
    return std::string("impl=") + (impl ? impl : "?") +
           " isa=" + std::to_string(static_cast<int>(dnnl::get_effective_cpu_isa()));
  }
};

// times one oneDNN matmul into o.c
void TimeDnnl(benchmark::State& state, Shape s, Operands& o, DnnlMatmul& mm) {
  for (auto _ : state) {
    mm.Run();
    benchmark::DoNotOptimize(o.c.data());
    benchmark::ClobberMemory();
  }
  SetRate(state, s);
  state.SetLabel(mm.Label());
}

void BM_Dnnl(benchmark::State& state, Shape s) {
  omp_set_num_threads(1);
  Operands o = MakeOperands(s);
  DnnlMatmul mm(s, o, dnnl::memory::data_type::f32, o.a.data(), o.b.data(), o.c.data());
  TimeDnnl(state, s, o, mm);
}

// bf16 = the upper 16 bits of the float, rounded to nearest even
uint16_t ToBf16(float x) {
  uint32_t u;
  std::memcpy(&u, &x, sizeof(u));
  u += 0x7fffu + ((u >> 16) & 1u);
  return static_cast<uint16_t>(u >> 16);
}

void BM_DnnlBf16(benchmark::State& state, Shape s) {
  omp_set_num_threads(1);
  Operands o = MakeOperands(s);
  std::vector<uint16_t> a(o.a.size()), b(o.b.size());
  for (size_t i = 0; i < a.size(); ++i) a[i] = ToBf16(o.a[i]);
  for (size_t i = 0; i < b.size(); ++i) b[i] = ToBf16(o.b[i]);
  DnnlMatmul mm(s, o, dnnl::memory::data_type::bf16, a.data(), b.data(), o.c.data());
  TimeDnnl(state, s, o, mm);
}
#endif

#if QWR_BENCH_HAVE_LIBXSMM
// libxsmm's kernels have no cache blocking of their own: one JIT kernel C(:, j:j+64) =
// A B(:, j:j+64) per block of 64 columns (the whole A, 256 × 256 floats, stays in L2)
void BM_Libxsmm(benchmark::State& state, Shape s) {
  if (s.trans_a || s.trans_b) {
    state.SkipWithError("libxsmm 1.17 JIT kernels: no transposed operands");
    return;
  }
  libxsmm_init();
  Operands o = MakeOperands(s);
  constexpr int kBlock = 64;
  const float alpha = 1.0f, beta = 0.0f;
  const libxsmm_blasint m = s.m, k = s.k, nb = kBlock, lda = o.lda, ldb = o.ldb, ldc = o.ldc;
  const int flags = LIBXSMM_GEMM_FLAG_NONE;
  const libxsmm_smmfunction kernel =
      libxsmm_smmdispatch(m, nb, k, &lda, &ldb, &ldc, &alpha, &beta, &flags, nullptr);
  if (kernel == nullptr || s.n % kBlock != 0) {
    state.SkipWithError("libxsmm: no JIT kernel for this shape");
    return;
  }
  for (auto _ : state) {
    for (int j = 0; j < s.n; j += kBlock) {
      kernel(o.a.data(), o.b.data() + size_t(j) * ldb, o.c.data() + size_t(j) * ldc);
    }
    benchmark::DoNotOptimize(o.c.data());
    benchmark::ClobberMemory();
  }
  SetRate(state, s);
  state.SetLabel(std::string("target=") + libxsmm_get_target_arch());
}
#endif

void RegisterAll() {
  for (const Shape& s : kShapes) {
    const std::string shape = s.name;
    auto add = [&](const char* backend, void (*fn)(benchmark::State&, Shape)) {
      benchmark::RegisterBenchmark(("BM_RawGemm/" + std::string(backend) + "/" + shape).c_str(), fn,
                                   s)
          ->Unit(benchmark::kMicrosecond);
    };
    add("qwr", BM_Qwr);
    add("qwr_bf16", BM_QwrBf16);
    add("eigen", BM_Eigen);
#if QWR_BENCH_HAVE_OPENBLAS
    add("openblas", BM_OpenBlas);
#endif
#if QWR_BENCH_HAVE_BLIS
    add("blis", BM_Blis);
#endif
#if QWR_BENCH_HAVE_DNNL
    add("dnnl", BM_Dnnl);
    add("dnnl_bf16", BM_DnnlBf16);
#endif
#if QWR_BENCH_HAVE_LIBXSMM
    add("libxsmm", BM_Libxsmm);
#endif
  }
}

}  // namespace
}  // namespace qwr::bench

int main(int argc, char** argv) {
  qwr::bench::RegisterAll();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
