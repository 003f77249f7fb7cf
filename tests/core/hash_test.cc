#include "core/hash.h"

#include <catch2/catch.hpp>

namespace qwr::core {
namespace {

TEST_CASE("Hash64 is FNV-1a with a splitmix64 finalizer, pinned by an independent value") {
  // computed by an independent Python implementation
  CHECK(Hash64("hello") == 0xf3e8eec5eb46e500ULL);
  CHECK(Hex64(0xf3e8eec5eb46e500ULL) == "f3e8eec5eb46e500");
  CHECK(Hash64("hello") != Hash64("hellp"));
  CHECK(Hasher().Add("hel").Add("lo").Digest() == Hash64("hello"));
}

}  // namespace
}  // namespace qwr::core
