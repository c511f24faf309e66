#include "sintonia/recorder/dataset_chunks.h"

#include <algorithm>

namespace sintonia::recorder {

std::uint32_t chunk_count(std::uint64_t size_bytes) {
  return static_cast<std::uint32_t>(std::max<std::uint64_t>(1, (size_bytes + kChunkBytes - 1) / kChunkBytes));
}

wire::DatasetChunk chunk_of(const mcap::Bytes& file, const std::string& request_id, std::uint32_t index) {
  wire::DatasetChunk c;
  c.request_id = request_id;
  c.index = index;
  c.count = chunk_count(file.size());
  c.size_bytes = file.size();
  const std::size_t from = std::min<std::size_t>(file.size(), std::size_t{index} * kChunkBytes);
  const std::size_t to = std::min(file.size(), from + kChunkBytes);
  c.data.assign(file.begin() + static_cast<std::ptrdiff_t>(from), file.begin() + static_cast<std::ptrdiff_t>(to));
  c.crc32 = mcap::crc32(mcap::ByteView(c.data));
  return c;
}

std::string ChunkAssembler::add(const wire::DatasetChunk& c) {
  if (c.size_bytes > kMaxDatasetBytes) {
    return "chunk of a " + std::to_string(c.size_bytes) + "-byte dataset (at most " +
           std::to_string(kMaxDatasetBytes) + ")";
  }
  if (c.count != chunk_count(c.size_bytes)) {
    return "chunk count " + std::to_string(c.count) + " does not fit a " + std::to_string(c.size_bytes) + "-byte dataset";
  }
  if (c.index >= c.count) return "chunk " + std::to_string(c.index) + " of " + std::to_string(c.count);
  const std::uint64_t size = std::min<std::uint64_t>(kChunkBytes, c.size_bytes - std::uint64_t{c.index} * kChunkBytes);
  if (c.data.size() != size) {
    return "chunk " + std::to_string(c.index) + " holds " + std::to_string(c.data.size()) + " bytes, not " + std::to_string(size);
  }
  if (count_ > 0 && c.size_bytes != size_bytes_) {
    return "chunk " + std::to_string(c.index) + " is of a " + std::to_string(c.size_bytes) + "-byte dataset, earlier ones of " +
           std::to_string(size_bytes_);
  }
  if (parts_.count(c.index)) return "chunk " + std::to_string(c.index) + " received twice";
  if (mcap::crc32(mcap::ByteView(c.data)) != c.crc32) return "chunk " + std::to_string(c.index) + ": CRC mismatch";
  count_ = c.count;
  size_bytes_ = c.size_bytes;
  parts_.emplace(c.index, c.data);
  return "";
}

std::string ChunkAssembler::assemble(const wire::DatasetReply& reply, mcap::Bytes& file) const {
  if (!complete()) {
    return std::to_string(received()) + " of " + std::to_string(reply.chunk_count) + " chunks received";
  }
  if (reply.chunk_count != count_ || reply.size_bytes != size_bytes_) {
    return "the reply says " + std::to_string(reply.chunk_count) + " chunks of " + std::to_string(reply.size_bytes) +
           " bytes, the chunks " + std::to_string(count_) + " of " + std::to_string(size_bytes_);
  }
  file.clear();
  file.reserve(size_bytes_);
  for (const auto& [index, data] : parts_) file.insert(file.end(), data.begin(), data.end());
  if (mcap::crc32(mcap::ByteView(file)) != reply.crc32) return "the dataset's CRC does not match the reply's";
  return "";
}

}  // namespace sintonia::recorder
