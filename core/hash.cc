#include "core/hash.h"

#include <fmt/format.h>

namespace qwr::core {

Hasher& Hasher::Add(std::string_view bytes) {
  for (unsigned char c : bytes) {
    state_ ^= c;
    state_ *= 0x100000001b3ULL;  // FNV-1a prime
  }
  return *this;
}

Hasher& Hasher::Add(uint64_t value) {
  char bytes[8];
  for (int i = 0; i < 8; ++i) bytes[i] = static_cast<char>((value >> (8 * i)) & 0xff);
  return Add(std::string_view(bytes, 8));
}

uint64_t Hash64(std::string_view bytes) { return Hasher().Add(bytes).Digest(); }

std::string Hex64(uint64_t value) { return fmt::format("{:016x}", value); }

std::string RunId(std::string_view algo, std::string_view canonical_settings, std::string_view env,
                  uint64_t seed) {
  Hasher h;
  // lengths first, so that field boundaries cannot shift
  for (std::string_view field : {algo, canonical_settings, env}) h.Add(field.size()).Add(field);
  return Hex64(h.Add(seed).Digest());
}

}  // namespace qwr::core
