// A stable 64-bit hash (FNV-1a followed by a splitmix64 finalizer) for run ids and stream names.
// Its values are part of the on-disk format: never change it.
#ifndef QWR_CORE_HASH_H_
#define QWR_CORE_HASH_H_

#include <cstdint>
#include <string>
#include <string_view>

namespace qwr::core {

// The splitmix64 finalizer: a bijective 64-bit mixer.
constexpr uint64_t Mix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

// Incremental hasher; Add() appends bytes, Digest() finalizes without consuming the state.
class Hasher {
 public:
  Hasher& Add(std::string_view bytes);
  Hasher& Add(uint64_t value);  // little-endian bytes of the value
  uint64_t Digest() const { return Mix64(state_); }

 private:
  uint64_t state_ = 0xcbf29ce484222325ULL;  // FNV-1a offset basis
};

// Hash64 of a byte string.
uint64_t Hash64(std::string_view bytes);

// 16 lowercase hex digits.
std::string Hex64(uint64_t value);

// The deterministic run id: 16 hex digits of the hash of algorithm name, the canonical resolved
// settings text (ParamSpec::Canonical, which excludes the budget), environment name and seed.
// Part of the database format: never change it.
std::string RunId(std::string_view algo, std::string_view canonical_settings, std::string_view env,
                  uint64_t seed);

}  // namespace qwr::core

#endif  // QWR_CORE_HASH_H_
