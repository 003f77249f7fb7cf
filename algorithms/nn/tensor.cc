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

namespace {

// the bodies of the read-only utilities, for a list of either kind of view
template <typename List>
Eigen::Index CountOf(const List& params) {
  Eigen::Index n = 0;
  for (const auto& p : params) n += p.size;
  return n;
}

template <typename T, typename List>
void Save(core::Writer& out, const List& params) {
  out.Tag("nn.params");
  out.U64(sizeof(T));
  out.U64(params.size());
  for (const auto& p : params) {
    out.Array(std::span<const T>(p.value, static_cast<size_t>(p.size)));
  }
}

template <typename T, typename List>
uint64_t HashOf(const List& params) {
  core::Hasher h;
  for (const auto& p : params) {
    h.Add(static_cast<uint64_t>(p.size));
    h.Add(std::string_view(reinterpret_cast<const char*>(p.value), p.size * sizeof(T)));
  }
  return h.Digest();
}

template <typename List>
bool AllFinite(const List& params) {
  for (const auto& p : params) {
    if (!p.Value().allFinite()) return false;
  }
  return true;
}

}  // namespace

template <typename T>
Eigen::Index ParamCount(const ParamList<T>& params) {
  return CountOf(params);
}

template <typename T>
Eigen::Index ParamCount(const ConstParamList<T>& params) {
  return CountOf(params);
}

template <typename T>
void SaveParams(core::Writer& out, const ParamList<T>& params) {
  Save<T>(out, params);
}

template <typename T>
void SaveParams(core::Writer& out, const ConstParamList<T>& params) {
  Save<T>(out, params);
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
  return HashOf<T>(params);
}

template <typename T>
uint64_t HashParams(const ConstParamList<T>& params) {
  return HashOf<T>(params);
}

template <typename T>
bool ParamsFinite(const ParamList<T>& params) {
  return AllFinite(params);
}

template <typename T>
bool ParamsFinite(const ConstParamList<T>& params) {
  return AllFinite(params);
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
  template Eigen::Index ParamCount<T>(const ConstParamList<T>&);              \
  template void SaveParams<T>(core::Writer&, const ParamList<T>&);            \
  template void SaveParams<T>(core::Writer&, const ConstParamList<T>&);       \
  template void LoadParams<T>(core::Reader&, const ParamList<T>&);            \
  template uint64_t HashParams<T>(const ParamList<T>&);                       \
  template uint64_t HashParams<T>(const ConstParamList<T>&);                  \
  template bool ParamsFinite<T>(const ParamList<T>&);                         \
  template bool ParamsFinite<T>(const ConstParamList<T>&);                    \
  template void CopyParamValues<T>(const ParamList<T>&, const ParamList<T>&); \
  template double GradNorm<T>(const ParamList<T>&);                           \
  template void ZeroGrads<T>(const ParamList<T>&);
QWR_NN_INSTANTIATE(float)
QWR_NN_INSTANTIATE(double)
#undef QWR_NN_INSTANTIATE

}  // namespace qwr::nn
