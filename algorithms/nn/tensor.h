// Matrix aliases, parameter views and whole-network parameter utilities (save/load, hash,
// finiteness, gradient norm). Every network in this folder stores a batch as a column-major
// matrix with one column per sample.
#ifndef QWR_ALGORITHMS_NN_TENSOR_H_
#define QWR_ALGORITHMS_NN_TENSOR_H_

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <vector>

#include "core/serialize.h"

namespace qwr::nn {

// A dynamic column-major matrix (rows = features, columns = samples).
template <typename T>
using Mat = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic>;
// A dynamic column vector.
template <typename T>
using Vec = Eigen::Matrix<T, Eigen::Dynamic, 1>;
// A read-only view of any column-major block with unit inner stride (no copy for a Mat).
template <typename T>
using ConstRef = Eigen::Ref<const Mat<T>>;

// Pins Eigen's cache sizes (L1 32 KiB, L2 256 KiB, L3 2 MiB) so that GEMM blocking, and with it
// the summation order of every product, is the same on every machine. Eigen otherwise queries
// the CPU at run time (Eigen::setCpuCacheSizes documents the knob). Idempotent; call it once at
// program start, before the first product; QNetwork's and PolicyNetwork's constructors call it
// too, so that agents built on them get pinned blocking by default. The values are at most the
// caches of any x86-64-v3 CPU, so blocks still fit.
void ConfigureEigenForReproducibility();

// One contiguous parameter block and its gradient, as optimizers see it. The pointers stay
// valid while the owning network lives (also across moves: Eigen's heap storage moves with it).
template <typename T>
struct ParamView {
  T* value = nullptr;
  T* grad = nullptr;
  Eigen::Index size = 0;

  Eigen::Map<Vec<T>> Value() const { return Eigen::Map<Vec<T>>(value, size); }
  Eigen::Map<Vec<T>> Grad() const { return Eigen::Map<Vec<T>>(grad, size); }
};

// A read-only view of one parameter block and its gradient, for code that only reads them.
template <typename T>
struct ConstParamView {
  const T* value = nullptr;
  const T* grad = nullptr;
  Eigen::Index size = 0;

  Eigen::Map<const Vec<T>> Value() const { return Eigen::Map<const Vec<T>>(value, size); }
  Eigen::Map<const Vec<T>> Grad() const { return Eigen::Map<const Vec<T>>(grad, size); }
};

// The parameter blocks of a network, in a fixed order.
template <typename T>
using ParamList = std::vector<ParamView<T>>;
template <typename T>
using ConstParamList = std::vector<ConstParamView<T>>;

// A view of parameter matrix `value` with gradient `grad` (same shape).
template <typename T, typename M>
ParamView<T> ViewOf(M& value, M& grad) {
  return ParamView<T>{value.data(), grad.data(), value.size()};
}
template <typename T, typename M>
ConstParamView<T> ConstViewOf(const M& value, const M& grad) {
  return ConstParamView<T>{value.data(), grad.data(), value.size()};
}

// ParamCount, SaveParams, HashParams and ParamsFinite only read: they take either kind of list.

// Total number of scalars.
template <typename T>
Eigen::Index ParamCount(const ParamList<T>& params);
template <typename T>
Eigen::Index ParamCount(const ConstParamList<T>& params);

// Writes every block's values (tagged, length-prefixed, raw bytes: bit-exact).
template <typename T>
void SaveParams(core::Writer& out, const ParamList<T>& params);
template <typename T>
void SaveParams(core::Writer& out, const ConstParamList<T>& params);
// Reads what SaveParams wrote; block count and sizes must match (RuntimeError otherwise).
template <typename T>
void LoadParams(core::Reader& in, const ParamList<T>& params);
// core::Hasher over the raw bytes of every block, in order.
template <typename T>
uint64_t HashParams(const ParamList<T>& params);
template <typename T>
uint64_t HashParams(const ConstParamList<T>& params);
// false if any value is NaN or infinite.
template <typename T>
bool ParamsFinite(const ParamList<T>& params);
template <typename T>
bool ParamsFinite(const ConstParamList<T>& params);
// Copies the values of `from` into `to` (same block sizes; used for target-network syncs).
template <typename T>
void CopyParamValues(const ParamList<T>& from, const ParamList<T>& to);
// Global L2 norm of all gradients, accumulated in double.
template <typename T>
double GradNorm(const ParamList<T>& params);
// Sets every gradient to zero.
template <typename T>
void ZeroGrads(const ParamList<T>& params);

}  // namespace qwr::nn

#endif  // QWR_ALGORITHMS_NN_TENSOR_H_
