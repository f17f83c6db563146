#include "ariadne/common/input_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <vector>

#include "ariadne/common/error.h"

namespace ariadne {
namespace {

std::string kindOf(mode_t mode) {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISFIFO(mode)) return "a FIFO";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a plain file";
}

std::string limitText(std::uint64_t bytes) {
  std::string out = std::to_string(bytes) + " bytes";
  if (bytes >= (1ull << 20) && bytes % (1ull << 20) == 0) out += " (" + std::to_string(bytes >> 20) + " MiB)";
  else if (bytes >= 1024 && bytes % 1024 == 0) out += " (" + std::to_string(bytes >> 10) + " KiB)";
  return out;
}

// One open descriptor, checked on itself (fstat), so the file judged is the file read.
class Opened {
 public:
  Opened(const std::string& path, std::uint64_t max_bytes, const std::string& what)
      : path_(path), max_(max_bytes), what_(what) {
    // O_NONBLOCK: opening a FIFO with no writer must not hang; it is refused just below.
    fd_.fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK | O_NOCTTY);
    if (fd_.fd < 0) throw InputError(path, 0, "cannot open " + what + " file (" + std::strerror(errno) + ")");
    struct stat st {};
    if (::fstat(fd_.fd, &st) != 0) fail("cannot stat " + what + " file (" + std::strerror(errno) + ")");
    if (!S_ISREG(st.st_mode)) fail("not a regular file (" + kindOf(st.st_mode) + ")");
    info_.size = std::uint64_t(st.st_size);
    info_.permissions = unsigned(st.st_mode & 07777);
    if (info_.size > max_)
      fail("is " + std::to_string(info_.size) + " bytes, the limit for " + what + " files is " + limitText(max_));
  }
  const InputFileInfo& info() const { return info_; }

  // Reads to the end in pieces; at most max + 1 bytes, so growth past the limit is seen, not read.
  void stream(const std::function<void(const char*, std::size_t)>& on, std::size_t piece) {
    std::vector<char> buf(std::max<std::size_t>(piece, 1));
    std::uint64_t total = 0;
    for (;;) {
      const std::size_t want = std::size_t(std::min<std::uint64_t>(buf.size(), max_ + 1 - total));
      const ssize_t n = ::read(fd_.fd, buf.data(), want);
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) fail("cannot read " + what_ + " file (" + std::strerror(errno) + ")");
      if (n == 0) return;
      total += std::uint64_t(n);
      if (total > max_) fail("grew past the limit for " + what_ + " files (" + limitText(max_) + ") while being read");
      on(buf.data(), std::size_t(n));
    }
  }

 private:
  [[noreturn]] void fail(const std::string& why) const { throw InputError(path_, 0, why); }

  std::string path_;
  std::uint64_t max_;
  std::string what_;
  // A member, so that the descriptor is closed when the constructor throws too.
  struct Fd {
    int fd = -1;
    Fd() = default;
    Fd(const Fd&) = delete;
    Fd& operator=(const Fd&) = delete;
    ~Fd() {
      if (fd >= 0) ::close(fd);
    }
  } fd_;
  InputFileInfo info_;
};

}  // namespace

InputFileInfo checkInputFile(const std::string& path, std::uint64_t max_bytes, const std::string& what) {
  return Opened(path, max_bytes, what).info();
}

InputFileInfo streamInputFile(const std::string& path, std::uint64_t max_bytes, const std::string& what,
                              const std::function<void(const char*, std::size_t)>& on, std::size_t piece) {
  Opened f(path, max_bytes, what);
  f.stream(on, piece);
  return f.info();
}

std::string readInputFile(const std::string& path, std::uint64_t max_bytes, const std::string& what,
                          InputFileInfo* info) {
  Opened f(path, max_bytes, what);
  std::string out;
  out.reserve(std::size_t(f.info().size));
  f.stream([&](const char* p, std::size_t n) { out.append(p, n); }, 1 << 20);
  if (info) *info = f.info();
  return out;
}

}  // namespace ariadne
