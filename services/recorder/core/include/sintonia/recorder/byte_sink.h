// Where a writer's bytes go. The core only sees this interface; the io target implements it on a
// POSIX file, tests implement it in memory.
#pragma once

#include <cstdint>
#include <string>

#include "sintonia/recorder/mcap_format.h"

namespace sintonia::recorder {

/// Outcome of an I/O operation: ok, or a message naming the file and the cause
/// (e.g. "write /data/a.mcap: No space left on device").
struct IoStatus {
  bool ok = true;
  std::string error;
  static IoStatus Ok() { return {}; }
  static IoStatus Fail(std::string e) { return {false, std::move(e)}; }
};

class ByteSink {
 public:
  virtual ~ByteSink() = default;
  /// Appends all of `data` or fails (a short write is a failure).
  virtual IoStatus write(mcap::ByteView data) = 0;
  /// Makes everything written so far durable (fdatasync on a file). Called after every chunk.
  virtual IoStatus sync() = 0;
  /// Flushes and releases the sink; later writes fail.
  virtual IoStatus close() = 0;
  /// Name for messages (a path for files).
  virtual std::string name() const = 0;
};

/// In-memory sink (tests, datasets). `capacity_bytes` > 0 makes writes past it fail like a full disk.
class MemorySink : public ByteSink {
 public:
  explicit MemorySink(std::string name = "memory", std::uint64_t capacity_bytes = 0)
      : name_(std::move(name)), capacity_bytes_(capacity_bytes) {}
  IoStatus write(mcap::ByteView data) override {
    if (closed_) return IoStatus::Fail("write " + name_ + ": sink closed");
    if (capacity_bytes_ > 0 && bytes_.size() + data.size() > capacity_bytes_) {
      return IoStatus::Fail("write " + name_ + ": No space left on device (limit " +
                            std::to_string(capacity_bytes_) + " bytes)");
    }
    bytes_.insert(bytes_.end(), data.begin(), data.end());
    return IoStatus::Ok();
  }
  IoStatus sync() override {
    ++syncs_;
    synced_size_ = bytes_.size();
    return IoStatus::Ok();
  }
  IoStatus close() override {
    closed_ = true;
    return IoStatus::Ok();
  }
  std::string name() const override { return name_; }

  const mcap::Bytes& bytes() const { return bytes_; }
  std::uint64_t syncs() const { return syncs_; }
  /// Bytes that were durable at the last sync(): what survives a crash.
  std::uint64_t synced_size() const { return synced_size_; }
  bool closed() const { return closed_; }

 private:
  std::string name_;
  std::uint64_t capacity_bytes_;
  mcap::Bytes bytes_;
  std::uint64_t syncs_ = 0;
  std::uint64_t synced_size_ = 0;
  bool closed_ = false;
};

}  // namespace sintonia::recorder
