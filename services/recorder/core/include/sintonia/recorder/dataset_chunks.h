// A dataset file travels over DDS in pieces: the recorder splits it into DatasetChunks, the
// requester puts them back together and checks them against the DatasetReply. Pure: no DDS here.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "sintonia/recorder/mcap_format.h"
#include "sintonia/wire/types.h"

namespace sintonia::recorder {

inline constexpr std::size_t kChunkBytes = 32 * 1024;               // data per chunk
inline constexpr std::uint64_t kMaxDatasetBytes = 128ull << 20;     // a larger dataset is refused

/// How many chunks a file of `size_bytes` travels in: at least one (an empty file is one empty chunk).
std::uint32_t chunk_count(std::uint64_t size_bytes);
/// Chunk `index` of `file` for request `request_id`: kChunkBytes of the file, the last one fewer.
wire::DatasetChunk chunk_of(const mcap::Bytes& file, const std::string& request_id, std::uint32_t index);

/// Collects the chunks of one request, in any order, each at most once. Bounded: the first chunk
/// fixes the size; a chunk that disagrees, repeats, is out of range, is not of the size its index
/// gives or fails its CRC is refused with the reason (and changes nothing).
class ChunkAssembler {
 public:
  /// "" when taken, else why not.
  std::string add(const wire::DatasetChunk& chunk);
  bool complete() const { return count_ > 0 && parts_.size() == count_; }
  std::uint32_t received() const { return static_cast<std::uint32_t>(parts_.size()); }
  /// The file, once complete() and the reply's size, count and CRC agree; "" or why not.
  std::string assemble(const wire::DatasetReply& reply, mcap::Bytes& file) const;

 private:
  std::uint32_t count_ = 0;
  std::uint64_t size_bytes_ = 0;
  std::map<std::uint32_t, std::vector<std::uint8_t>> parts_;
};

}  // namespace sintonia::recorder
