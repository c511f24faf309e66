#include "posix_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace sintonia::recorder {
namespace {

std::string err(const std::string& what, const std::string& path, int e) {
  return what + " " + path + ": " + std::strerror(e);
}

// A sink whose sync() does nothing, for CPU-only benchmarks.
class NoSyncSink : public ByteSink {
 public:
  explicit NoSyncSink(std::unique_ptr<PosixFileSink> s) : s_(std::move(s)) {}
  IoStatus write(mcap::ByteView d) override { return s_->write(d); }
  IoStatus sync() override { return IoStatus::Ok(); }
  IoStatus close() override { return s_->close(); }
  std::string name() const override { return s_->name(); }

 private:
  std::unique_ptr<PosixFileSink> s_;
};

}  // namespace

std::unique_ptr<PosixFileSink> PosixFileSink::create(const std::string& path, IoStatus& status,
                                                     std::uint64_t limit_bytes) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) {
    status = IoStatus::Fail(err("create", path, errno));
    return nullptr;
  }
  status = IoStatus::Ok();
  return std::unique_ptr<PosixFileSink>(new PosixFileSink(fd, path, limit_bytes));
}

PosixFileSink::~PosixFileSink() {
  if (fd_ >= 0) ::close(fd_);
}

IoStatus PosixFileSink::write(mcap::ByteView data) {
  if (fd_ < 0) return IoStatus::Fail("write " + path_ + ": file closed");
  if (limit_ > 0 && written_ + data.size() > limit_) {
    return IoStatus::Fail(err("write", path_, ENOSPC) + " (size limit " + std::to_string(limit_) + " bytes)");
  }
  const std::uint8_t* p = data.data();
  std::size_t n = data.size();
  while (n > 0) {
    const ssize_t w = ::write(fd_, p, n);
    if (w < 0) {
      if (errno == EINTR) continue;
      return IoStatus::Fail(err("write", path_, errno));
    }
    p += w;
    n -= static_cast<std::size_t>(w);
    written_ += static_cast<std::uint64_t>(w);
  }
  return IoStatus::Ok();
}

IoStatus PosixFileSink::sync() {
  if (fd_ < 0) return IoStatus::Fail("sync " + path_ + ": file closed");
  if (::fdatasync(fd_) != 0) return IoStatus::Fail(err("fdatasync", path_, errno));
  return IoStatus::Ok();
}

IoStatus PosixFileSink::close() {
  if (fd_ < 0) return IoStatus::Ok();
  const int r = ::close(fd_);
  fd_ = -1;
  if (r != 0) return IoStatus::Fail(err("close", path_, errno));
  return IoStatus::Ok();
}

IoStatus PosixFileSystem::make_directories(const std::string& path) {
  std::string cur;
  std::size_t pos = 0;
  while (pos <= path.size()) {
    const std::size_t next = path.find('/', pos);
    cur = path.substr(0, next == std::string::npos ? path.size() : next);
    if (!cur.empty()) {
      if (::mkdir(cur.c_str(), 0755) != 0 && errno != EEXIST) {
        return IoStatus::Fail(err("mkdir", cur, errno));
      }
      struct stat st {};
      if (::stat(cur.c_str(), &st) != 0) return IoStatus::Fail(err("stat", cur, errno));
      if (!S_ISDIR(st.st_mode)) return IoStatus::Fail(err("mkdir", cur, ENOTDIR));
    }
    if (next == std::string::npos) break;
    pos = next + 1;
  }
  return IoStatus::Ok();
}

std::unique_ptr<ByteSink> PosixFileSystem::create(const std::string& path, IoStatus& status) {
  auto s = PosixFileSink::create(path, status, limit_);
  if (!s) return nullptr;
  if (sync_) return s;
  return std::make_unique<NoSyncSink>(std::move(s));
}

bool read_file(const std::string& path, mcap::Bytes& out, std::string& error) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    error = err("open", path, errno);
    return false;
  }
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    error = err("stat", path, errno);
    ::close(fd);
    return false;
  }
  out.resize(static_cast<std::size_t>(st.st_size));
  std::size_t got = 0;
  while (got < out.size()) {
    const ssize_t r = ::read(fd, out.data() + got, out.size() - got);
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) {
      error = r < 0 ? err("read", path, errno) : "read " + path + ": file shrank while reading";
      ::close(fd);
      return false;
    }
    got += static_cast<std::size_t>(r);
  }
  ::close(fd);
  return true;
}

}  // namespace sintonia::recorder
