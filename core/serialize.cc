#include "core/serialize.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/error.h"
#include "core/process.h"

namespace qwr::core {

void Writer::Str(std::string_view s) {
  U64(s.size());
  Raw(s.data(), s.size());
}

std::string Reader::Str() {
  const uint64_t n = U64();
  Need(n);
  std::string out(bytes_.substr(pos_, n));
  pos_ += n;
  return out;
}

void Reader::Tag(std::string_view expected) {
  const size_t at = pos_;
  const uint64_t n = U64();
  if (n > 64 || pos_ + n > bytes_.size() || bytes_.substr(pos_, n) != expected) {
    pos_ = at;
    Fail("expected section '" + std::string(expected) + "' at byte " + std::to_string(at));
  }
  pos_ += n;
}

void Reader::Need(uint64_t n) const {
  if (n > bytes_.size() - pos_) {
    Fail("truncated: needed " + std::to_string(n) + " bytes at byte " + std::to_string(pos_) +
         " of " + std::to_string(bytes_.size()));
  }
}

void Reader::Fail(const std::string& what) const { throw RuntimeError(source_ + ": " + what); }

void WriteFileAtomic(const std::string& path, std::string_view bytes) {
  namespace fs = std::filesystem;
  const fs::path target(path);
  const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
  const std::string tmp = TempPathFor(path);
  auto fail = [&](const std::string& what) {
    const int err = errno;
    ::unlink(tmp.c_str());
    // a full disk names the disk, not the file
    const std::string why =
        err == ENOSPC || err == EDQUOT
            ? std::string(std::strerror(err)) + ": the file system of " + dir.string() + " is full"
            : std::string(std::strerror(err));
    throw RuntimeError("cannot write " + path + ": " + what + " (" + why + ")");
  };
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) fail("open of the temporary file");
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      ::close(fd);
      fail("write");
    }
    done += static_cast<size_t>(n);
  }
  if (::fsync(fd) != 0) {
    ::close(fd);
    fail("fsync");
  }
  if (::close(fd) != 0) fail("close");
  if (::rename(tmp.c_str(), path.c_str()) != 0) fail("rename");
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw RuntimeError("cannot read " + path + ": " + std::strerror(errno));
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw RuntimeError("cannot read " + path + ": I/O error");
  return ss.str();
}

}  // namespace qwr::core
