// Random numbers: a fully specified engine and our own distributions, so that a seed gives the
// same bits with every compiler and standard library.
//
// Engine: xoshiro256** (Blackman & Vigna 2018), state seeded by four successive splitmix64
// outputs of the seed.
//
// Stream derivation (the one function through which all randomness of a run flows):
//   Rng::Derive(run_seed, name) seeds the engine with
//   Hasher().Add(run_seed).Add(name).Digest()   (see core/hash.h)
// The harness uses the names "env" (training environment resets), "agent" (exploration and
// minibatch sampling), "eval" (evaluation episodes) and "init" (network initialization);
// sub-streams append a path, e.g. "eval/3". Different names give independent streams.
#ifndef QWR_CORE_RNG_H_
#define QWR_CORE_RNG_H_

#include <array>
#include <cstdint>
#include <span>
#include <string_view>

namespace qwr::core {

class Writer;
class Reader;

class Rng {
 public:
  explicit Rng(uint64_t seed = 0);

  // The stream `name` of run `run_seed` (see the header comment).
  static Rng Derive(uint64_t run_seed, std::string_view name);
  // A child stream of this one, without advancing this one.
  Rng Fork(std::string_view name) const;

  // 64 random bits.
  uint64_t NextU64();
  // Uniform in [0, 1) with 53 random bits.
  double Uniform();
  // Uniform in [lo, hi).
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  // Uniform integer in [0, n), unbiased (Lemire's multiply-and-reject); n > 0.
  uint64_t UniformInt(uint64_t n);
  // Standard normal (Marsaglia's polar method; the second value of each pair is cached).
  double Normal();
  // Index i with probability probs[i] / sum(probs); inverse CDF with one uniform draw.
  int Categorical(std::span<const double> probs);
  int Categorical(std::span<const float> probs);
  // true with probability p.
  bool Bernoulli(double p) { return Uniform() < p; }

  // Exact state round trip (engine words and the cached normal).
  void Save(Writer& out) const;
  void Load(Reader& in);
  bool operator==(const Rng& other) const = default;

 private:
  std::array<uint64_t, 4> s_{};
  bool has_spare_ = false;
  double spare_ = 0.0;
};

}  // namespace qwr::core

#endif  // QWR_CORE_RNG_H_
