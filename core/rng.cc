#include "core/rng.h"

#include <cmath>

#include "core/hash.h"
#include "core/serialize.h"

namespace qwr::core {
namespace {

constexpr uint64_t Rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

template <typename T>
int CategoricalImpl(Rng& rng, std::span<const T> probs) {
  double total = 0.0;
  for (T p : probs) total += p;
  const double u = rng.Uniform() * total;
  double acc = 0.0;
  for (size_t i = 0; i < probs.size(); ++i) {
    acc += probs[i];
    if (u < acc) return static_cast<int>(i);
  }
  // rounding left u at the very top: the last index with positive mass
  for (size_t i = probs.size(); i-- > 0;) {
    if (probs[i] > 0) return static_cast<int>(i);
  }
  return static_cast<int>(probs.size()) - 1;
}

}  // namespace

Rng::Rng(uint64_t seed) {
  // four successive splitmix64 outputs
  uint64_t x = seed;
  for (auto& word : s_) {
    word = Mix64(x);
    x += 0x9e3779b97f4a7c15ULL;
  }
}

Rng Rng::Derive(uint64_t run_seed, std::string_view name) {
  return Rng(Hasher().Add(run_seed).Add(name).Digest());
}

Rng Rng::Fork(std::string_view name) const {
  Hasher h;
  for (uint64_t word : s_) h.Add(word);
  return Rng(h.Add(name).Digest());
}

uint64_t Rng::NextU64() {
  const uint64_t result = Rotl(s_[1] * 5, 7) * 9;
  const uint64_t t = s_[1] << 17;
  s_[2] ^= s_[0];
  s_[3] ^= s_[1];
  s_[1] ^= s_[2];
  s_[0] ^= s_[3];
  s_[2] ^= t;
  s_[3] = Rotl(s_[3], 45);
  return result;
}

double Rng::Uniform() { return static_cast<double>(NextU64() >> 11) * 0x1.0p-53; }

uint64_t Rng::UniformInt(uint64_t n) {
  unsigned __int128 m = static_cast<unsigned __int128>(NextU64()) * n;
  uint64_t low = static_cast<uint64_t>(m);
  if (low < n) {
    const uint64_t threshold = (0 - n) % n;
    while (low < threshold) {
      m = static_cast<unsigned __int128>(NextU64()) * n;
      low = static_cast<uint64_t>(m);
    }
  }
  return static_cast<uint64_t>(m >> 64);
}

double Rng::Normal() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  double u, v, s;
  do {
    u = 2.0 * Uniform() - 1.0;
    v = 2.0 * Uniform() - 1.0;
    s = u * u + v * v;
  } while (s >= 1.0 || s == 0.0);
  const double factor = std::sqrt(-2.0 * std::log(s) / s);
  spare_ = v * factor;
  has_spare_ = true;
  return u * factor;
}

int Rng::Categorical(std::span<const double> probs) { return CategoricalImpl(*this, probs); }
int Rng::Categorical(std::span<const float> probs) { return CategoricalImpl(*this, probs); }

void Rng::Save(Writer& out) const {
  for (uint64_t word : s_) out.U64(word);
  out.U8(has_spare_ ? 1 : 0);
  out.F64(spare_);
}

void Rng::Load(Reader& in) {
  for (auto& word : s_) word = in.U64();
  has_spare_ = in.U8() != 0;
  spare_ = in.F64();
}

}  // namespace qwr::core
