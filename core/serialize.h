// Binary serialization for checkpoints: little-endian fixed-width values, length-prefixed
// strings and arrays, and named section tags that make a mismatched file fail loudly.
#ifndef QWR_CORE_SERIALIZE_H_
#define QWR_CORE_SERIALIZE_H_

#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace qwr::core {

// Appends values to a byte string.
class Writer {
 public:
  void U8(uint8_t v) { Raw(&v, 1); }
  void U64(uint64_t v) { Raw(&v, 8); }
  void I64(int64_t v) { Raw(&v, 8); }
  void F64(double v) { Raw(&v, 8); }
  void Str(std::string_view s);
  // a section marker checked by Reader::Tag
  void Tag(std::string_view name) { Str(name); }
  template <typename T>
  void Array(std::span<const T> values) {
    static_assert(std::is_trivially_copyable_v<T>);
    U64(values.size());
    Raw(values.data(), values.size() * sizeof(T));
  }
  template <typename T>
  void Vec(const std::vector<T>& values) {
    Array(std::span<const T>(values));
  }
  void Raw(const void* data, size_t n) { bytes_.append(static_cast<const char*>(data), n); }

  const std::string& bytes() const { return bytes_; }
  std::string Take() { return std::move(bytes_); }

 private:
  std::string bytes_;
};

// Reads what a Writer wrote; every read past the end or a wrong tag throws RuntimeError naming
// the `source` given at construction (e.g. the checkpoint path).
class Reader {
 public:
  Reader(std::string_view bytes, std::string source) : bytes_(bytes), source_(std::move(source)) {}

  uint8_t U8() { return Pod<uint8_t>(); }
  uint64_t U64() { return Pod<uint64_t>(); }
  int64_t I64() { return Pod<int64_t>(); }
  double F64() { return Pod<double>(); }
  std::string Str();
  void Tag(std::string_view expected);
  template <typename T>
  std::vector<T> Vec() {
    const uint64_t n = U64();
    // n * sizeof(T) may overflow: compare counts, not byte sizes
    if (n > Remaining() / sizeof(T)) Need(Remaining() + 1);
    std::vector<T> out(n);
    Raw(out.data(), n * sizeof(T));
    return out;
  }
  // reads an array whose length must equal out.size()
  template <typename T>
  void ArrayInto(std::span<T> out) {
    const uint64_t n = U64();
    if (n != out.size())
      Fail("array of " + std::to_string(n) + " values where " + std::to_string(out.size()) +
           " were expected");
    Raw(out.data(), n * sizeof(T));
  }
  void Raw(void* data, size_t n) {
    Need(n);
    // an empty array's data() may be null, which memcpy must not get even for 0 bytes (found
    // by fuzz_checkpoint)
    if (n > 0) std::memcpy(data, bytes_.data() + pos_, n);
    pos_ += n;
  }
  bool AtEnd() const { return pos_ == bytes_.size(); }
  size_t Remaining() const { return bytes_.size() - pos_; }
  [[noreturn]] void Fail(const std::string& what) const;

 private:
  template <typename T>
  T Pod() {
    T v;
    Raw(&v, sizeof(T));
    return v;
  }
  void Need(uint64_t n) const;

  std::string_view bytes_;
  size_t pos_ = 0;
  std::string source_;
};

// Writes `bytes` to `path` atomically: temp file in the same folder (core::TempPathFor: it names
// this host and pid), fsync, rename, fsync of the folder. Throws RuntimeError on any failure; the
// old file is intact until the rename.
void WriteFileAtomic(const std::string& path, std::string_view bytes);

// The whole file; throws RuntimeError naming the path if it cannot be read.
std::string ReadFile(const std::string& path);

}  // namespace qwr::core

#endif  // QWR_CORE_SERIALIZE_H_
