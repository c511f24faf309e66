// POSIX file I/O for the recorder: a ByteSink on a file (write + fdatasync), a FileSystem, and
// whole-file reading. Errors carry the path and strerror(errno).
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "byte_sink.h"
#include "recorder.h"

namespace sintonia::recorder {

/// A new file opened O_WRONLY|O_CREAT|O_EXCL (0644). sync() is fdatasync(). `limit_bytes` > 0
/// makes writes past it fail with ENOSPC's message, like a full disk (tests).
class PosixFileSink : public ByteSink {
 public:
  /// nullptr and `status` set on failure (e.g. "create /x/a.mcap: Permission denied").
  static std::unique_ptr<PosixFileSink> create(const std::string& path, IoStatus& status,
                                               std::uint64_t limit_bytes = 0);
  ~PosixFileSink() override;
  IoStatus write(mcap::ByteView data) override;
  IoStatus sync() override;
  IoStatus close() override;
  std::string name() const override { return path_; }

 private:
  PosixFileSink(int fd, std::string path, std::uint64_t limit) : fd_(fd), path_(std::move(path)), limit_(limit) {}
  int fd_;
  std::string path_;
  std::uint64_t limit_;
  std::uint64_t written_ = 0;
};

class PosixFileSystem : public FileSystem {
 public:
  /// `sync` false turns sync() into a no-op (benchmarks of the CPU path only).
  explicit PosixFileSystem(bool sync = true, std::uint64_t limit_bytes_per_file = 0)
      : sync_(sync), limit_(limit_bytes_per_file) {}
  IoStatus make_directories(const std::string& path) override;
  std::unique_ptr<ByteSink> create(const std::string& path, IoStatus& status) override;

 private:
  bool sync_;
  std::uint64_t limit_;
};

/// Reads a whole file. Returns false and sets `error` on failure.
bool read_file(const std::string& path, mcap::Bytes& out, std::string& error);

}  // namespace sintonia::recorder
