// The matrix products of the networks, behind one backend chosen at configure time:
//   libxsmm (the default build): JIT-generated float kernels for the CPU it runs on (libxsmm
//     picks the instruction set itself, e.g. AVX-512 "cpx"), called per block of columns;
//     bf16 operands with fp32 accumulation for MatMulBf16.
//   eigen (QWR_PORTABLE=ON, and every double product): Eigen's GEMM with pinned cache sizes,
//     whose bits are the same on every machine of one ISA.
// Single-threaded: each product runs on the calling thread. Deterministic: for one binary on one
// CPU the blocking, and with it the summation order, depends only on the shapes.
#ifndef QWR_ALGORITHMS_NN_GEMM_H_
#define QWR_ALGORITHMS_NN_GEMM_H_

#include <cstdint>
#include <string>
#include <vector>

#include "algorithms/nn/tensor.h"

namespace qwr::nn {

// What a run records about its matrix products.
struct GemmBackendInfo {
  std::string name;     // "libxsmm" or "eigen"
  std::string version;  // the library's version
  std::string kernel;   // the instruction set its kernels use (libxsmm's target arch, or the
                        // build's -march for Eigen)
  int threads = 1;
};
GemmBackendInfo GemmBackend();
// "name version kernel threads=N": one string for provenance and checkpoints.
std::string GemmBackendString();

// Threads of the blocked backend's products (default 1; `qwr run --threads N`). Work is split
// by whole blocks of columns and every column is computed by the same kernel whatever the
// thread count, so the bits do not depend on it. Call between products, never during one.
// Eigen's build stays at 1 thread (UsageError for more).
void SetGemmThreads(int threads);
int GemmThreads();

// Runs fn(ctx, worker, begin, end) over contiguous parts of [0, count), one part per thread
// (worker 0 is the caller), and returns when all are done. Inside a worker it runs inline.
// Allocation-free after the threads exist.
void ParallelFor(Eigen::Index count, void (*fn)(void*, int, Eigen::Index, Eigen::Index), void* ctx);

// Called with a half-open range [begin, end) of columns of the destination once they hold
// their final product, so that per-column passes run while the block is still in cache.
// Every column is passed exactly once; in increasing order with one thread, and with more
// threads from several threads at once (for disjoint columns).
template <typename T>
class ColumnEpilogue {
 public:
  virtual ~ColumnEpilogue() = default;
  virtual void operator()(Eigen::Index begin, Eigen::Index end) = 0;
};

// C = op(A) op(B) (accumulate: C += op(A) op(B)), op = transpose when the flag is set; C must
// already have its shape. Then `epilogue` (if given) over every column.
template <typename T>
void MatMul(const ConstRef<T>& a, bool trans_a, const ConstRef<T>& b, bool trans_b,
            Eigen::Ref<Mat<T>> c, bool accumulate = false, ColumnEpilogue<T>* epilogue = nullptr);

// true when MatMul runs in blocks of columns (libxsmm), so that an epilogue sees each block while
// it is in cache; false for Eigen, where it runs once after the whole product
bool GemmBlocksColumns();

// true when this build has bf16 kernels (libxsmm); MatMulBf16 throws otherwise
bool HaveBf16Gemm();

// bf16 numbers as stored: the upper half of a float, rounded to nearest even.
uint16_t ToBf16(float x);
float FromBf16(uint16_t x);

// A float weight matrix W (m × k) rounded to bf16 in the layout the bf16 kernels read; Pack
// again after W changes.
class Bf16Weights {
 public:
  void Pack(const ConstRef<float>& w);
  Eigen::Index rows() const { return rows_; }
  Eigen::Index cols() const { return cols_; }
  const uint16_t* data() const { return packed_.data(); }

 private:
  Eigen::Index rows_ = 0, cols_ = 0;
  std::vector<uint16_t> packed_;  // k/2 × m × 2 ("VNNI2"), k padded to even
};

// Activations (k × n) rounded to bf16, column-major, k padded to even with zeros.
class Bf16Activations {
 public:
  void Pack(const ConstRef<float>& x);
  Eigen::Index rows() const { return rows_; }
  Eigen::Index cols() const { return cols_; }
  Eigen::Index padded_rows() const { return (rows_ + 1) / 2 * 2; }
  const uint16_t* data() const { return packed_.data(); }

 private:
  Eigen::Index rows_ = 0, cols_ = 0;
  std::vector<uint16_t> packed_;
};

// C (m × n, fp32) = W X with bf16 operands and fp32 accumulation, then `epilogue`.
void MatMulBf16(const Bf16Weights& w, const Bf16Activations& x, Eigen::Ref<Mat<float>> c,
                ColumnEpilogue<float>* epilogue = nullptr);

}  // namespace qwr::nn

#endif  // QWR_ALGORITHMS_NN_GEMM_H_
