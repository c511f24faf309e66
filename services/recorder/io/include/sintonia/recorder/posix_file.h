// POSIX file I/O for the recorder: a ByteSink on a file (write + fdatasync), a FileSystem, and
// whole-file reading. Errors carry the path and strerror(errno).
#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "sintonia/recorder/byte_sink.h"
#include "sintonia/recorder/recorder.h"

namespace sintonia::recorder {

/// Runs fdatasync() on a thread of its own, so that the ingest thread never waits for the disk.
/// Requests for the same file coalesce. Data handed to write() is in the kernel already, so a
/// process crash (kill -9) loses nothing that was written; background syncing only widens what a
/// power loss can take, to the chunks written since the last completed fdatasync.
class BackgroundSyncer {
 public:
  BackgroundSyncer();
  ~BackgroundSyncer();  // finishes pending syncs, joins
  BackgroundSyncer(const BackgroundSyncer&) = delete;
  BackgroundSyncer& operator=(const BackgroundSyncer&) = delete;
  /// Queues an fdatasync of `fd`; returns at once. `path` names the file in errors.
  void request(int fd, const std::string& path);
  /// Drops a pending request for `fd` and waits while it is being synced: call before close(fd).
  void forget(int fd);
  /// The error of the last failed background fdatasync of `fd` ("" if none), cleared on read.
  std::string take_error(int fd);
  std::uint64_t completed() const;

 private:
  void run();
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::deque<std::pair<int, std::string>> pending_;
  int busy_ = -1;
  bool stop_ = false;
  std::uint64_t completed_ = 0;
  std::map<int, std::string> errors_;
  std::thread thread_;
};

/// A new file opened O_WRONLY|O_CREAT|O_EXCL (0644). sync() is fdatasync(), inline or handed to a
/// BackgroundSyncer. `limit_bytes` > 0 makes writes past it fail with ENOSPC's message, like a
/// full disk (tests).
class PosixFileSink : public ByteSink {
 public:
  /// nullptr and `status` set on failure (e.g. "create /x/a.mcap: Permission denied").
  /// `syncer` (not owned, may be null) must outlive the sink.
  static std::unique_ptr<PosixFileSink> create(const std::string& path, IoStatus& status,
                                               std::uint64_t limit_bytes = 0,
                                               BackgroundSyncer* syncer = nullptr);
  ~PosixFileSink() override;
  IoStatus write(mcap::ByteView data) override;
  IoStatus sync() override;
  IoStatus close() override;
  std::string name() const override { return path_; }

 private:
  PosixFileSink(int fd, std::string path, std::uint64_t limit, BackgroundSyncer* syncer)
      : fd_(fd), path_(std::move(path)), limit_(limit), syncer_(syncer) {}
  int fd_;
  std::string path_;
  std::uint64_t limit_;
  BackgroundSyncer* syncer_;
  std::uint64_t written_ = 0;
};

/// How sinks made by PosixFileSystem honour sync() (called once per closed chunk):
///   kInline      fdatasync in the calling thread (strongest; the ingest thread waits for the disk)
///   kBackground  fdatasync on a BackgroundSyncer thread (the daemon's default)
///   kOff         no fdatasync (benchmarks of the CPU path; a kill -9 still loses nothing written)
enum class SyncMode { kInline, kBackground, kOff };

class PosixFileSystem : public FileSystem {
 public:
  explicit PosixFileSystem(SyncMode mode = SyncMode::kInline, std::uint64_t limit_bytes_per_file = 0);
  IoStatus make_directories(const std::string& path) override;
  std::unique_ptr<ByteSink> create(const std::string& path, IoStatus& status) override;
  IoStatus remove(const std::string& path) override;
  IoStatus rename(const std::string& from, const std::string& to) override;
  IoStatus list(const std::string& dir, std::vector<std::string>& names) override;
  IoStatus read(const std::string& path, mcap::Bytes& out) override;
  /// Background fdatasyncs completed (kBackground).
  std::uint64_t background_syncs() const { return syncer_ ? syncer_->completed() : 0; }

 private:
  SyncMode mode_;
  std::uint64_t limit_;
  std::unique_ptr<BackgroundSyncer> syncer_;
};

/// Reads a whole file. Returns false and sets `error` on failure.
bool read_file(const std::string& path, mcap::Bytes& out, std::string& error);

}  // namespace sintonia::recorder
