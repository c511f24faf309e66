// Synthetic loop streams for the recorder tests, deterministic (fixed seeds), and an in-memory
// file system.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "sintonia/recorder/recorder.h"
#include "sintonia/recorder/recording_types.h"

namespace sintonia::recorder::testing {

/// Batches of one loop: batch b holds samples [b * batch_size, (b + 1) * batch_size), stamps
/// t0_ns + seq * ts, values from a seeded generator (exact doubles).
class StreamGenerator {
 public:
  StreamGenerator(std::string asset, std::string loop, std::uint64_t seed, std::size_t batch_size = 10,
                  double ts_s = 0.001, std::int64_t t0_ns = 1'700'000'000'000'000'000LL);
  wire::SampleBatch batch(std::uint64_t index) const;
  /// The rows the recorder should hold for batch `index`.
  std::vector<SampleRow> rows(std::uint64_t index) const;
  std::int64_t stamp_ns(std::uint64_t seq) const;
  const std::string& asset() const { return asset_; }
  const std::string& loop() const { return loop_; }
  std::size_t batch_size() const { return batch_size_; }

 private:
  std::string asset_;
  std::string loop_;
  std::uint64_t seed_;
  std::size_t batch_size_;
  double ts_s_;
  std::int64_t t0_ns_;
};

/// Files in memory. Paths under a prefix in `unwritable` fail make_directories/create with
/// EACCES's message; files under a prefix in `capacity` get that byte limit ("disk full").
class MemoryFileSystem : public FileSystem {
 public:
  IoStatus make_directories(const std::string& path) override;
  std::unique_ptr<ByteSink> create(const std::string& path, IoStatus& status) override;
  IoStatus remove(const std::string& path) override;
  IoStatus rename(const std::string& from, const std::string& to) override;
  IoStatus list(const std::string& dir, std::vector<std::string>& names) override;
  IoStatus read(const std::string& path, mcap::Bytes& out) override;
  /// A file holding `bytes` (a file found in a loop directory at start, a corrupt one).
  void put(const std::string& path, const mcap::Bytes& bytes);

  std::set<std::string> unwritable;
  std::map<std::string, std::uint64_t> capacity;
  std::map<std::string, MemorySink*> files;  // every file created and not removed (owned by the recorder while open)
  std::vector<std::string> order;            // creation order
  // Sinks outlive the recorder: ownership is shared with the file system.
  std::vector<std::shared_ptr<MemorySink>> storage;
};

}  // namespace sintonia::recorder::testing
