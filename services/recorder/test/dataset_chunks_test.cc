// Datasets in pieces: what the recorder splits, the requester puts back exactly, and nothing else.
#include "sintonia/recorder/dataset_chunks.h"

#include <gtest/gtest.h>

#include <algorithm>

namespace sintonia::recorder {
namespace {

mcap::Bytes file_of(std::size_t n) {
  mcap::Bytes b(n);
  for (std::size_t i = 0; i < n; ++i) b[i] = static_cast<std::uint8_t>((i * 131 + 7) % 251);
  return b;
}

std::vector<wire::DatasetChunk> split_into_chunks(const mcap::Bytes& file, const std::string& id) {
  std::vector<wire::DatasetChunk> out;
  for (std::uint32_t i = 0; i < chunk_count(file.size()); ++i) out.push_back(chunk_of(file, id, i));
  return out;
}

wire::DatasetReply reply_for(const mcap::Bytes& file, const std::vector<wire::DatasetChunk>& chunks) {
  wire::DatasetReply r;
  r.size_bytes = file.size();
  r.chunk_count = static_cast<std::uint32_t>(chunks.size());
  r.crc32 = mcap::crc32(mcap::ByteView(file));
  return r;
}

TEST(DatasetChunks, SplitsIntoFullChunksAndAShorterLast) {
  const mcap::Bytes file = file_of(2 * kChunkBytes + 5);
  const auto chunks = split_into_chunks(file, "ds-1");
  ASSERT_EQ(chunks.size(), 3u);
  EXPECT_EQ(chunks[0].data.size(), kChunkBytes);
  EXPECT_EQ(chunks[1].data.size(), kChunkBytes);
  EXPECT_EQ(chunks[2].data.size(), 5u);
  for (const auto& c : chunks) {
    EXPECT_EQ(c.request_id, "ds-1");
    EXPECT_EQ(c.count, 3u);
    EXPECT_EQ(c.size_bytes, file.size());
  }
  EXPECT_EQ(split_into_chunks(mcap::Bytes{}, "empty").size(), 1u);
}

TEST(DatasetChunks, ReassemblesInAnyOrderByteForByte) {
  const mcap::Bytes file = file_of(3 * kChunkBytes + 1000);
  auto chunks = split_into_chunks(file, "ds");
  std::reverse(chunks.begin(), chunks.end());
  ChunkAssembler a;
  for (const auto& c : chunks) {
    EXPECT_FALSE(a.complete());
    ASSERT_EQ(a.add(c), "");
  }
  ASSERT_TRUE(a.complete());
  mcap::Bytes out;
  ASSERT_EQ(a.assemble(reply_for(file, chunks), out), "");
  EXPECT_EQ(out, file);
}

TEST(DatasetChunks, RefusesWhatTheRecorderNeverSendsAndKeepsWhatItHas) {
  const mcap::Bytes file = file_of(2 * kChunkBytes + 10);
  const auto chunks = split_into_chunks(file, "ds");
  ChunkAssembler a;
  ASSERT_EQ(a.add(chunks[0]), "");
  EXPECT_EQ(a.add(chunks[0]), "chunk 0 received twice");
  auto flipped = chunks[1];
  flipped.data[17] ^= 0x01;
  EXPECT_EQ(a.add(flipped), "chunk 1: CRC mismatch");
  auto beyond = chunks[1];
  beyond.index = 3;
  EXPECT_EQ(a.add(beyond), "chunk 3 of 3");
  auto miscounted = chunks[1];
  miscounted.count = 4;
  EXPECT_EQ(a.add(miscounted), "chunk count 4 does not fit a 65546-byte dataset");
  auto short_chunk = chunks[1];
  short_chunk.data.resize(100);
  short_chunk.crc32 = mcap::crc32(mcap::ByteView(short_chunk.data));
  EXPECT_EQ(a.add(short_chunk), "chunk 1 holds 100 bytes, not 32768");
  auto other = split_into_chunks(file_of(kChunkBytes + 1), "ds")[1];
  EXPECT_EQ(a.add(other), "chunk 1 is of a 32769-byte dataset, earlier ones of 65546");
  auto huge = chunks[0];
  huge.size_bytes = kMaxDatasetBytes + 1;
  EXPECT_EQ(a.add(huge), "chunk of a 134217729-byte dataset (at most 134217728)");
  EXPECT_EQ(a.received(), 1u);  // none of the refusals changed anything
  mcap::Bytes out;
  EXPECT_EQ(a.assemble(reply_for(file, chunks), out), "1 of 3 chunks received");
  ASSERT_EQ(a.add(chunks[1]), "");
  ASSERT_EQ(a.add(chunks[2]), "");
  auto wrong = reply_for(file, chunks);
  wrong.crc32 ^= 1;
  EXPECT_EQ(a.assemble(wrong, out), "the dataset's CRC does not match the reply's");
  wrong = reply_for(file, chunks);
  wrong.size_bytes = 5;
  EXPECT_EQ(a.assemble(wrong, out), "the reply says 3 chunks of 5 bytes, the chunks 3 of 65546");
  ASSERT_EQ(a.assemble(reply_for(file, chunks), out), "");
  EXPECT_EQ(out, file);
}

}  // namespace
}  // namespace sintonia::recorder
