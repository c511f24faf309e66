#include "sintonia/recorder/posix_file.h"

#include <dirent.h>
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

BackgroundSyncer::BackgroundSyncer() : thread_([this] { run(); }) {}

BackgroundSyncer::~BackgroundSyncer() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  thread_.join();
}

void BackgroundSyncer::request(int fd, const std::string& path) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    for (const auto& p : pending_) {
      if (p.first == fd) return;  // coalesced: one fdatasync covers every write before it runs
    }
    pending_.emplace_back(fd, path);
  }
  cv_.notify_all();
}

void BackgroundSyncer::forget(int fd) {
  std::unique_lock<std::mutex> lock(mu_);
  for (auto it = pending_.begin(); it != pending_.end();) {
    it = it->first == fd ? pending_.erase(it) : std::next(it);
  }
  cv_.wait(lock, [&] { return busy_ != fd; });
  errors_.erase(fd);
}

std::string BackgroundSyncer::take_error(int fd) {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = errors_.find(fd);
  if (it == errors_.end()) return "";
  std::string e = std::move(it->second);
  errors_.erase(it);
  return e;
}

std::uint64_t BackgroundSyncer::completed() const {
  std::lock_guard<std::mutex> lock(mu_);
  return completed_;
}

void BackgroundSyncer::run() {
  std::unique_lock<std::mutex> lock(mu_);
  while (true) {
    cv_.wait(lock, [&] { return stop_ || !pending_.empty(); });
    if (pending_.empty()) return;  // stop_ and nothing left
    auto [fd, path] = pending_.front();
    pending_.pop_front();
    busy_ = fd;
    lock.unlock();
    const int r = ::fdatasync(fd);
    const int e = errno;
    lock.lock();
    busy_ = -1;
    ++completed_;
    if (r != 0) errors_[fd] = err("fdatasync", path, e);
    cv_.notify_all();
  }
}

std::unique_ptr<PosixFileSink> PosixFileSink::create(const std::string& path, IoStatus& status,
                                                     std::uint64_t limit_bytes, BackgroundSyncer* syncer) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) {
    status = IoStatus::Fail(err("create", path, errno));
    return nullptr;
  }
  status = IoStatus::Ok();
  return std::unique_ptr<PosixFileSink>(new PosixFileSink(fd, path, limit_bytes, syncer));
}

PosixFileSink::~PosixFileSink() {
  if (fd_ >= 0) {
    if (syncer_ != nullptr) syncer_->forget(fd_);
    ::close(fd_);
  }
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
  if (syncer_ != nullptr) {
    // A failure of the previous background sync surfaces here, one chunk late.
    const std::string e = syncer_->take_error(fd_);
    if (!e.empty()) return IoStatus::Fail(e);
    syncer_->request(fd_, path_);
    return IoStatus::Ok();
  }
  if (::fdatasync(fd_) != 0) return IoStatus::Fail(err("fdatasync", path_, errno));
  return IoStatus::Ok();
}

IoStatus PosixFileSink::close() {
  if (fd_ < 0) return IoStatus::Ok();
  std::string sync_error;
  if (syncer_ != nullptr) {
    syncer_->forget(fd_);
    sync_error = syncer_->take_error(fd_);
    // The request forget() dropped, done here: a closed file is durable.
    if (sync_error.empty() && ::fdatasync(fd_) != 0) sync_error = err("fdatasync", path_, errno);
  }
  const int r = ::close(fd_);
  const int e = errno;
  fd_ = -1;
  if (!sync_error.empty()) return IoStatus::Fail(sync_error);
  if (r != 0) return IoStatus::Fail(err("close", path_, e));
  return IoStatus::Ok();
}

IoStatus PosixFileSystem::remove(const std::string& path) {
  if (::unlink(path.c_str()) != 0) return IoStatus::Fail(err("unlink", path, errno));
  return IoStatus::Ok();
}

IoStatus PosixFileSystem::rename(const std::string& from, const std::string& to) {
  if (::rename(from.c_str(), to.c_str()) != 0) return IoStatus::Fail(err("rename", from + " to " + to, errno));
  return IoStatus::Ok();
}

IoStatus PosixFileSystem::list(const std::string& dir, std::vector<std::string>& names) {
  names.clear();
  DIR* d = ::opendir(dir.c_str());
  if (d == nullptr) {
    if (errno == ENOENT) return IoStatus::Ok();
    return IoStatus::Fail(err("opendir", dir, errno));
  }
  while (const dirent* e = ::readdir(d)) {
    const std::string n = e->d_name;
    struct stat st {};
    if (::stat((dir + "/" + n).c_str(), &st) == 0 && S_ISREG(st.st_mode)) names.push_back(n);
  }
  ::closedir(d);
  return IoStatus::Ok();
}

IoStatus PosixFileSystem::read(const std::string& path, mcap::Bytes& out) {
  std::string error;
  if (!read_file(path, out, error)) return IoStatus::Fail(error);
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

PosixFileSystem::PosixFileSystem(SyncMode mode, std::uint64_t limit_bytes_per_file)
    : mode_(mode), limit_(limit_bytes_per_file) {
  if (mode_ == SyncMode::kBackground) syncer_ = std::make_unique<BackgroundSyncer>();
}

std::unique_ptr<ByteSink> PosixFileSystem::create(const std::string& path, IoStatus& status) {
  auto s = PosixFileSink::create(path, status, limit_, syncer_.get());
  if (!s) return nullptr;
  if (mode_ != SyncMode::kOff) return s;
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
