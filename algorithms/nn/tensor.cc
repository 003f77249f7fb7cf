#include "algorithms/nn/tensor.h"

#include <cmath>
#include <string>
#include <string_view>

#include "core/error.h"
#include "core/hash.h"

namespace qwr::nn {

void ConfigureEigenForReproducibility() {
  Eigen::setCpuCacheSizes(/*l1=*/32 * 1024, /*l2=*/256 * 1024, /*l3=*/2 * 1024 * 1024);
}

template <typename T>
Eigen::Index ParamCount(const ParamList<T>& params) {
  Eigen::Index n = 0;
  for (const auto& p : params) n += p.size;
  return n;
}

template <typename T>
void SaveParams(core::Writer& out, const ParamList<T>& params) {
  out.Tag("nn.params");
  out.U64(sizeof(T));
  out.U64(params.size());
  for (const auto& p : params) {
    out.Array(std::span<const T>(p.value, static_cast<size_t>(p.size)));
  }
}

template <typename T>
void LoadParams(core::Reader& in, const ParamList<T>& params) {
  in.Tag("nn.params");
  if (in.U64() != sizeof(T)) in.Fail("parameters were saved with another scalar type");
  const uint64_t blocks = in.U64();
  if (blocks != params.size()) {
    in.Fail("network with " + std::to_string(blocks) + " parameter blocks where " +
            std::to_string(params.size()) + " were expected");
  }
  for (const auto& p : params) in.ArrayInto(std::span<T>(p.value, static_cast<size_t>(p.size)));
}

template <typename T>
uint64_t HashParams(const ParamList<T>& params) {
  core::Hasher h;
  for (const auto& p : params) {
    h.Add(static_cast<uint64_t>(p.size));
    h.Add(std::string_view(reinterpret_cast<const char*>(p.value), p.size * sizeof(T)));
  }
  return h.Digest();
}

template <typename T>
bool ParamsFinite(const ParamList<T>& params) {
  for (const auto& p : params) {
    if (!p.Value().allFinite()) return false;
  }
  return true;
}

template <typename T>
void CopyParamValues(const ParamList<T>& from, const ParamList<T>& to) {
  if (from.size() != to.size()) throw core::RuntimeError("CopyParamValues: block count differs");
  for (size_t i = 0; i < from.size(); ++i) {
    if (from[i].size != to[i].size) throw core::RuntimeError("CopyParamValues: size differs");
    to[i].Value() = from[i].Value();
  }
}

template <typename T>
double GradNorm(const ParamList<T>& params) {
  double sum = 0.0;
  for (const auto& p : params) sum += p.Grad().template cast<double>().squaredNorm();
  return std::sqrt(sum);
}

template <typename T>
void ZeroGrads(const ParamList<T>& params) {
  for (const auto& p : params) p.Grad().setZero();
}

#define QWR_NN_INSTANTIATE(T)                                                 \
  template Eigen::Index ParamCount<T>(const ParamList<T>&);                   \
  template void SaveParams<T>(core::Writer&, const ParamList<T>&);            \
  template void LoadParams<T>(core::Reader&, const ParamList<T>&);            \
  template uint64_t HashParams<T>(const ParamList<T>&);                       \
  template bool ParamsFinite<T>(const ParamList<T>&);                         \
  template void CopyParamValues<T>(const ParamList<T>&, const ParamList<T>&); \
  template double GradNorm<T>(const ParamList<T>&);                           \
  template void ZeroGrads<T>(const ParamList<T>&);
QWR_NN_INSTANTIATE(float)
QWR_NN_INSTANTIATE(double)
#undef QWR_NN_INSTANTIATE

}  // namespace qwr::nn
