#include "algorithms/nn/gemm.h"

#include <algorithm>
#include <condition_variable>
#include <cstring>
#include <mutex>
#include <thread>
#include <type_traits>

#include "core/error.h"

#if QWR_GEMM_LIBXSMM
#include <libxsmm.h>
#endif

namespace qwr::nn {
namespace {

// a fixed set of worker threads; each ParallelFor is one generation of work
class Pool {
 public:
  ~Pool() { Resize(1); }
  int size() const { return size_; }
  void Resize(int threads) {
    {
      std::lock_guard lock(mutex_);
      stop_ = true;
      ++generation_;
    }
    wake_.notify_all();
    for (auto& t : workers_) t.join();
    workers_.clear();
    stop_ = false;
    size_ = threads;
    for (int w = 1; w < threads; ++w) {
      workers_.emplace_back([this, w, start = generation_] { Work(w, start); });
    }
  }
  void Run(Eigen::Index count, void (*fn)(void*, int, Eigen::Index, Eigen::Index), void* ctx) {
    {
      std::lock_guard lock(mutex_);
      fn_ = fn;
      ctx_ = ctx;
      count_ = count;
      pending_ = size_ - 1;
      ++generation_;
    }
    wake_.notify_all();
    RunPart(0);
    std::unique_lock lock(mutex_);
    done_.wait(lock, [this] { return pending_ == 0; });
  }

 private:
  void RunPart(int worker) {
    const Eigen::Index per = (count_ + size_ - 1) / size_;
    const Eigen::Index begin = std::min(count_, per * worker);
    const Eigen::Index end = std::min(count_, begin + per);
    if (begin < end) fn_(ctx_, worker, begin, end);
  }
  void Work(int worker, uint64_t seen) {
    in_worker = true;
    for (;;) {
      {
        std::unique_lock lock(mutex_);
        wake_.wait(lock, [&] { return generation_ != seen; });
        seen = generation_;
        if (stop_) return;
      }
      RunPart(worker);
      {
        std::lock_guard lock(mutex_);
        --pending_;
      }
      done_.notify_one();
    }
  }

 public:
  static thread_local bool in_worker;

 private:
  std::mutex mutex_;
  std::condition_variable wake_, done_;
  std::vector<std::thread> workers_;
  int size_ = 1;
  bool stop_ = false;
  uint64_t generation_ = 0;
  int pending_ = 0;
  void (*fn_)(void*, int, Eigen::Index, Eigen::Index) = nullptr;
  void* ctx_ = nullptr;
  Eigen::Index count_ = 0;
};
thread_local bool Pool::in_worker = false;

Pool& ThePool() {
  static Pool pool;
  return pool;
}

// Eigen's products, written exactly as the layers wrote them before the backend existed, so
// that the portable build keeps its bits
template <typename T>
void EigenMatMul(const ConstRef<T>& a, bool trans_a, const ConstRef<T>& b, bool trans_b,
                 Eigen::Ref<Mat<T>> c, bool accumulate) {
  if (trans_a && trans_b) {
    if (accumulate) {
      c.noalias() += a.transpose() * b.transpose();
    } else {
      c.noalias() = a.transpose() * b.transpose();
    }
  } else if (trans_a) {
    if (accumulate) {
      c.noalias() += a.transpose() * b;
    } else {
      c.noalias() = a.transpose() * b;
    }
  } else if (trans_b) {
    if (accumulate) {
      c.noalias() += a * b.transpose();
    } else {
      c.noalias() = a * b.transpose();
    }
  } else if (accumulate) {
    c.noalias() += a * b;
  } else {
    c.noalias() = a * b;
  }
}

#if QWR_GEMM_LIBXSMM
// columns of C per kernel call: a 256 × 64 float block of C (64 KiB) stays in L2 for the
// epilogue, and A is read from L2 once per block
constexpr Eigen::Index kColumnBlock = 64;

struct XsmmInit {
  XsmmInit() { libxsmm_init(); }
};
void EnsureInit() { static XsmmInit once; }

// C = op(A) op(B) through libxsmm's JIT kernels; false when libxsmm has no kernel for the shape
// (the caller then uses Eigen)
bool XsmmMatMul(const ConstRef<float>& a, bool trans_a, const ConstRef<float>& b, bool trans_b,
                Eigen::Ref<Mat<float>> c, bool accumulate, ColumnEpilogue<float>* epilogue) {
  EnsureInit();
  const libxsmm_blasint m = c.rows(), n = c.cols();
  const libxsmm_blasint k = trans_a ? a.rows() : a.cols();
  // libxsmm 1.17's JIT has no transposed A: Aᵀ goes through a workspace (m × k, at most the
  // size of a layer's weights, so small against the product)
  // (it only grows, so that steps of alternating shapes allocate nothing once warm)
  static thread_local std::vector<float> a_t;
  const float* a_ptr = a.data();
  libxsmm_blasint lda = a.outerStride();
  if (trans_a) {
    if (a_t.size() < static_cast<size_t>(m * k)) a_t.resize(static_cast<size_t>(m * k));
    Eigen::Map<Mat<float>>(a_t.data(), m, k).noalias() = a.transpose();
    a_ptr = a_t.data();
    lda = m;
  }
  const libxsmm_blasint ldb = b.outerStride(), ldc = c.outerStride();
  const float alpha = 1.0f, beta = accumulate ? 1.0f : 0.0f;
  const int flags = trans_b ? LIBXSMM_GEMM_FLAG_TRANS_B : LIBXSMM_GEMM_FLAG_NONE;
  const libxsmm_blasint full = std::min<libxsmm_blasint>(kColumnBlock, n);
  const libxsmm_blasint rest = n % full;
  const libxsmm_smmfunction kernel =
      libxsmm_smmdispatch(m, full, k, &lda, &ldb, &ldc, &alpha, &beta, &flags, nullptr);
  const libxsmm_smmfunction tail =
      rest == 0 ? kernel
                : libxsmm_smmdispatch(m, rest, k, &lda, &ldb, &ldc, &alpha, &beta, &flags, nullptr);
  if (kernel == nullptr || tail == nullptr) return false;
  struct Job {
    libxsmm_smmfunction kernel, tail;
    const float *a, *b;
    float* c;
    libxsmm_blasint n, full, ldb, ldc;
    bool trans_b;
    ColumnEpilogue<float>* epilogue;
  } job{kernel, tail, a_ptr, b.data(), c.data(), n, full, ldb, ldc, trans_b, epilogue};
  const Eigen::Index blocks = (n + full - 1) / full;
  ParallelFor(
      blocks,
      [](void* ctx, int, Eigen::Index first, Eigen::Index last) {
        const Job& t = *static_cast<const Job*>(ctx);
        for (Eigen::Index blk = first; blk < last; ++blk) {
          const libxsmm_blasint j = static_cast<libxsmm_blasint>(blk) * t.full;
          const libxsmm_blasint cols = std::min(t.full, t.n - j);
          // column j of op(B): column j of B, or row j of Bᵀ's storage
          const float* b_ptr = t.trans_b ? t.b + j : t.b + j * t.ldb;
          (cols == t.full ? t.kernel : t.tail)(t.a, b_ptr, t.c + j * t.ldc);
          if (t.epilogue != nullptr) (*t.epilogue)(j, j + cols);
        }
      },
      &job);
  return true;
}
#endif

}  // namespace

GemmBackendInfo GemmBackend() {
  GemmBackendInfo info;
#if QWR_GEMM_LIBXSMM
  EnsureInit();
  info.name = "libxsmm";
  info.version = LIBXSMM_CONFIG_VERSION;
  info.kernel = libxsmm_get_target_arch();
#else
  info.name = "eigen";
  info.version = std::to_string(EIGEN_WORLD_VERSION) + "." + std::to_string(EIGEN_MAJOR_VERSION) +
                 "." + std::to_string(EIGEN_MINOR_VERSION);
  info.kernel = QWR_GEMM_ISA;
#endif
  info.threads = GemmThreads();
  return info;
}

void SetGemmThreads(int threads) {
  if (threads < 1 || threads > 256) {
    throw core::UsageError("threads must be in [1, 256], got " + std::to_string(threads));
  }
#if !QWR_GEMM_LIBXSMM
  if (threads != 1) {
    throw core::UsageError(
        "threads > 1 needs the libxsmm GEMM backend (this build is Eigen, "
        "-DQWR_PORTABLE=ON, single-threaded)");
  }
#endif
  if (threads != ThePool().size()) ThePool().Resize(threads);
}

int GemmThreads() { return ThePool().size(); }

void ParallelFor(Eigen::Index count, void (*fn)(void*, int, Eigen::Index, Eigen::Index),
                 void* ctx) {
  Pool& pool = ThePool();
  if (pool.size() == 1 || Pool::in_worker || count <= 1) {
    if (count > 0) fn(ctx, 0, 0, count);
    return;
  }
  // the caller works as worker 0: products it starts inside run inline too
  Pool::in_worker = true;
  pool.Run(count, fn, ctx);
  Pool::in_worker = false;
}

std::string GemmBackendString() {
  const GemmBackendInfo info = GemmBackend();
  return info.name + " " + info.version + " " + info.kernel +
         " threads=" + std::to_string(info.threads);
}

template <typename T>
void MatMul(const ConstRef<T>& a, bool trans_a, const ConstRef<T>& b, bool trans_b,
            Eigen::Ref<Mat<T>> c, bool accumulate, ColumnEpilogue<T>* epilogue) {
  const Eigen::Index m = trans_a ? a.cols() : a.rows(), k = trans_a ? a.rows() : a.cols();
  const Eigen::Index kb = trans_b ? b.cols() : b.rows(), n = trans_b ? b.rows() : b.cols();
  if (k != kb || c.rows() != m || c.cols() != n) {
    throw core::RuntimeError("MatMul: shapes do not match (" + std::to_string(m) + "x" +
                             std::to_string(k) + " times " + std::to_string(kb) + "x" +
                             std::to_string(n) + " into " + std::to_string(c.rows()) + "x" +
                             std::to_string(c.cols()) + ")");
  }
#if QWR_GEMM_LIBXSMM
  if constexpr (std::is_same_v<T, float>) {
    // matrix-vector shapes (the value head, one column) stay with Eigen's GEMV
    if (m >= 4 && n >= 4 && k >= 1 && !(trans_a && trans_b) &&
        XsmmMatMul(a, trans_a, b, trans_b, c, accumulate, epilogue)) {
      return;
    }
  }
#endif
  EigenMatMul<T>(a, trans_a, b, trans_b, c, accumulate);
  if (epilogue != nullptr && n > 0) (*epilogue)(0, n);
}

bool GemmBlocksColumns() {
#if QWR_GEMM_LIBXSMM
  return true;
#else
  return false;
#endif
}

bool HaveBf16Gemm() {
#if QWR_GEMM_LIBXSMM
  return true;
#else
  return false;
#endif
}

uint16_t ToBf16(float x) {
  uint32_t u;
  std::memcpy(&u, &x, sizeof(u));
  if ((u & 0x7f800000u) == 0x7f800000u && (u & 0x007fffffu) != 0) {
    return static_cast<uint16_t>((u >> 16) | 0x40u);  // NaN stays a (quiet) NaN
  }
  u += 0x7fffu + ((u >> 16) & 1u);
  return static_cast<uint16_t>(u >> 16);
}

float FromBf16(uint16_t x) {
  const uint32_t u = static_cast<uint32_t>(x) << 16;
  float f;
  std::memcpy(&f, &u, sizeof(f));
  return f;
}

void Bf16Weights::Pack(const ConstRef<float>& w) {
  rows_ = w.rows();
  cols_ = w.cols();
  const Eigen::Index pairs = (cols_ + 1) / 2;
  packed_.resize(static_cast<size_t>(pairs * rows_ * 2));
  // element (i, k) at ((k / 2) · m + i) · 2 + k % 2; the padding column is zero
  for (Eigen::Index p = 0; p < pairs; ++p) {
    for (Eigen::Index i = 0; i < rows_; ++i) {
      uint16_t* dst = &packed_[static_cast<size_t>((p * rows_ + i) * 2)];
      dst[0] = ToBf16(w(i, 2 * p));
      dst[1] = 2 * p + 1 < cols_ ? ToBf16(w(i, 2 * p + 1)) : uint16_t{0};
    }
  }
}

void Bf16Activations::Pack(const ConstRef<float>& x) {
  rows_ = x.rows();
  cols_ = x.cols();
  const Eigen::Index ld = padded_rows();
  packed_.resize(static_cast<size_t>(ld * cols_));
  for (Eigen::Index j = 0; j < cols_; ++j) {
    uint16_t* dst = &packed_[static_cast<size_t>(j * ld)];
    const float* src = x.col(j).data();
    for (Eigen::Index i = 0; i < rows_; ++i) dst[i] = ToBf16(src[i]);
    if (ld != rows_) dst[rows_] = 0;
  }
}

void MatMulBf16(const Bf16Weights& w, const Bf16Activations& x, Eigen::Ref<Mat<float>> c,
                ColumnEpilogue<float>* epilogue) {
  if (w.cols() != x.rows() || c.rows() != w.rows() || c.cols() != x.cols()) {
    throw core::RuntimeError("MatMulBf16: shapes do not match");
  }
#if QWR_GEMM_LIBXSMM
  EnsureInit();
  const libxsmm_blasint m = c.rows(), n = c.cols(), k = x.padded_rows();
  const libxsmm_blasint lda = m, ldb = k, ldc = c.outerStride();
  const float alpha = 1.0f, beta = 0.0f;
  const int flags = LIBXSMM_GEMM_FLAG_VNNI_A;
  const libxsmm_blasint full = std::min<libxsmm_blasint>(kColumnBlock, n);
  const libxsmm_blasint rest = n % full;
  const libxsmm_bsmmfunction kernel =
      libxsmm_bsmmdispatch(m, full, k, &lda, &ldb, &ldc, &alpha, &beta, &flags, nullptr);
  const libxsmm_bsmmfunction tail =
      rest == 0
          ? kernel
          : libxsmm_bsmmdispatch(m, rest, k, &lda, &ldb, &ldc, &alpha, &beta, &flags, nullptr);
  if (kernel == nullptr || tail == nullptr) {
    throw core::RuntimeError("MatMulBf16: libxsmm has no bf16 kernel for " + std::to_string(m) +
                             "x" + std::to_string(k) + "x" + std::to_string(n));
  }
  const auto* a_ptr = reinterpret_cast<const libxsmm_bfloat16*>(w.data());
  const auto* b_ptr = reinterpret_cast<const libxsmm_bfloat16*>(x.data());
  for (libxsmm_blasint j = 0; j < n; j += full) {
    const libxsmm_blasint cols = std::min(full, n - j);
    (cols == full ? kernel : tail)(a_ptr, b_ptr + j * ldb, c.data() + j * ldc);
    if (epilogue != nullptr) (*epilogue)(j, j + cols);
  }
#else
  throw core::UsageError("precision = bf16 needs the libxsmm backend (this build is " +
                         GemmBackendString() + "; configure without QWR_PORTABLE)");
#endif
}

template void MatMul<float>(const ConstRef<float>&, bool, const ConstRef<float>&, bool,
                            Eigen::Ref<Mat<float>>, bool, ColumnEpilogue<float>*);
template void MatMul<double>(const ConstRef<double>&, bool, const ConstRef<double>&, bool,
                             Eigen::Ref<Mat<double>>, bool, ColumnEpilogue<double>*);

}  // namespace qwr::nn
