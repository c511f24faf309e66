#include <gtest/gtest.h>

#include <cstring>
#include <random>

#include "sintonia/recorder/byte_sink.h"
#include "sintonia/recorder/mcap_reader.h"
#include "sintonia/recorder/mcap_writer.h"
#include "sintonia/recorder/recover.h"

namespace sintonia::recorder::mcap {
namespace {

struct Msg {
  std::uint16_t channel;
  std::uint32_t seq;
  std::uint64_t t;
  Bytes data;
  bool operator==(const Msg&) const = default;
};

class Collect : public RecordVisitor {
 public:
  void on_schema(const Schema& s) override { schemas.push_back(s); }
  void on_channel(const Channel& c) override { channels.push_back(c); }
  void on_message(const MessageView& m) override {
    msgs.push_back({m.channel_id, m.sequence, m.log_time_ns, Bytes(m.data.begin(), m.data.end())});
  }
  void on_metadata(const Metadata& m) override { metadata.push_back(m); }
  std::vector<Schema> schemas;
  std::vector<Channel> channels;
  std::vector<Msg> msgs;
  std::vector<Metadata> metadata;
};

// Deterministic messages: 2 channels, payload 20..120 bytes of compressible content.
std::vector<Msg> make_messages(int n, std::uint64_t seed = 7) {
  std::mt19937_64 rng(seed);
  std::vector<Msg> out;
  for (int i = 0; i < n; ++i) {
    Msg m{static_cast<std::uint16_t>(i % 2), static_cast<std::uint32_t>(i), 1'000'000ULL * i, {}};
    const int len = 20 + static_cast<int>(rng() % 100);
    for (int k = 0; k < len; ++k) m.data.push_back(static_cast<std::uint8_t>((k % 7 == 0) ? rng() : k));
    out.push_back(std::move(m));
  }
  return out;
}

// Writes `msgs`; returns the writer state before close through `flushed_before_close`.
void write_all(McapWriter& w, const std::vector<Msg>& msgs) {
  const auto s = w.add_schema("test.Blob", "protobuf", Bytes{0x0a, 0x00});
  w.add_channel("/a", s, "protobuf", {{"k", "v"}});
  w.add_channel("/b", s, "protobuf", {});
  for (const auto& m : msgs) ASSERT_TRUE(w.write_message(m.channel, m.seq, m.t, m.t, m.data).ok);
}

class WriterByCompression : public ::testing::TestWithParam<Compression> {};

TEST_P(WriterByCompression, ClosedFileRoundTripsWithValidCrcsAndIndexes) {
  MemorySink sink;
  WriterOptions o;
  o.compression = GetParam();
  o.chunk_size_bytes = 4096;
  McapWriter w(sink, o);
  const auto msgs = make_messages(500);
  write_all(w, msgs);
  w.add_metadata("m", {{"x", "1"}});
  ASSERT_TRUE(w.close().ok);
  EXPECT_TRUE(sink.closed());

  Collect c;
  const ScanReport r = scan_mcap(sink.bytes(), c);
  EXPECT_TRUE(r.complete) << r.problem;
  EXPECT_EQ(r.header.profile, "protobuf");
  EXPECT_TRUE(r.data_crc_present);
  EXPECT_TRUE(r.data_crc_ok);
  EXPECT_TRUE(r.summary_crc_ok);
  EXPECT_EQ(c.msgs, msgs);
  ASSERT_EQ(c.channels.size(), 2U);
  EXPECT_EQ(c.channels[0].metadata.at("k"), "v");
  ASSERT_EQ(c.metadata.size(), 1U);
  ASSERT_TRUE(r.statistics.has_value());
  EXPECT_EQ(r.statistics->message_count, 500U);
  EXPECT_EQ(r.statistics->channel_message_counts.at(0), 250U);
  EXPECT_EQ(r.statistics->message_end_time_ns, 499'000'000U);
  EXPECT_EQ(r.statistics->chunk_count, r.chunk_count);
  EXPECT_EQ(r.chunk_indexes.size(), r.chunk_count);
  EXPECT_EQ(r.summary_schema_count, 1U);
  EXPECT_EQ(r.summary_channel_count, 2U);
  EXPECT_GT(r.chunk_count, 5U);
  EXPECT_EQ(*r.compressions.begin(), compression_name(GetParam()));
  EXPECT_EQ(verify_indexes(sink.bytes(), r), "");
  // One sync per chunk plus the final one.
  EXPECT_EQ(sink.syncs(), r.chunk_count + 1);
}

INSTANTIATE_TEST_SUITE_P(All, WriterByCompression,
                         ::testing::Values(Compression::kNone, Compression::kZstd, Compression::kLz4));

TEST_P(WriterByCompression, IndexedReadGivesTheMessagesOfATimeRangeAndChannel) {
  MemorySink sink;
  WriterOptions o;
  o.compression = GetParam();
  o.chunk_size_bytes = 2048;
  McapWriter w(sink, o);
  const auto msgs = make_messages(400);
  write_all(w, msgs);
  ASSERT_TRUE(w.close().ok);
  const IndexedMcap ix = open_indexed(sink.bytes());
  EXPECT_EQ(ix.header.profile, "protobuf");
  ASSERT_EQ(ix.channels.size(), 2U);
  EXPECT_EQ(ix.channels.at(1).topic, "/b");
  EXPECT_EQ(ix.schemas.at(1).name, "test.Blob");
  ASSERT_TRUE(ix.statistics);
  EXPECT_EQ(ix.statistics->message_count, 400U);
  Collect all;
  read_indexed(sink.bytes(), ix, all);
  EXPECT_EQ(all.msgs, msgs);
  // Channel 1 (odd i) over [100 ms, 199 ms]: i = 101, 103, ..., 199.
  Collect part;
  read_indexed(sink.bytes(), ix, part, 100'000'000, 199'000'000, {1});
  std::vector<Msg> expect;
  for (const auto& m : msgs) {
    if (m.channel == 1 && m.t >= 100'000'000 && m.t <= 199'000'000) expect.push_back(m);
  }
  ASSERT_EQ(expect.size(), 50U);
  EXPECT_EQ(part.msgs, expect);
}

// One flipped offset: a MessageIndex entry pointing past the end of its chunk is a format error
// naming the problem, never a read out of bounds (it crashed `sintonia record export` and the
// recorder's dataset requests). The old bounds check wrapped around and read before or past the
// buffer, which without AddressSanitizer may go unnoticed: this test fails on the old code only in
// a sanitizer build.
TEST(OpenIndexed, AMessageIndexOffsetPastItsChunkIsAFormatErrorNotACrash) {
  MemorySink sink;
  WriterOptions o;
  o.compression = Compression::kNone;
  McapWriter w(sink, o);
  write_all(w, make_messages(100));
  ASSERT_TRUE(w.close().ok);
  Bytes file(sink.bytes().begin(), sink.bytes().end());
  const IndexedMcap ix = open_indexed(file);
  ASSERT_FALSE(ix.chunk_indexes.empty());
  const std::uint64_t mi = ix.chunk_indexes.front().message_index_offsets.begin()->second;
  // opcode, length, channel_id, entries length, then the first entry's log time and offset.
  const std::uint64_t bad = 0xfffffffffffffff0ULL;
  std::memcpy(file.data() + mi + 9 + 2 + 4 + 8, &bad, 8);
  Collect all;
  try {
    read_indexed(file, open_indexed(file), all);
    FAIL() << "read a message at offset " << bad;
  } catch (const FormatError& e) {
    EXPECT_EQ(std::string(e.what()), "message index entry does not point at a Message");
  }
  RecordVisitor nothing;  // the full scan sees the flipped bytes through the data section's CRC
  EXPECT_EQ(verify_indexes(file, scan_mcap(file, nothing)), "file is not complete: data section CRC mismatch");
}

TEST(OpenIndexed, RefusesAFileThatWasNotClosed) {
  MemorySink sink;
  McapWriter w(sink, WriterOptions{});
  write_all(w, make_messages(100));
  w.flush_chunk();
  try {
    open_indexed(sink.bytes());
    FAIL();
  } catch (const FormatError& e) {
    EXPECT_EQ(std::string(e.what()), "no trailing magic: the file was not closed (recover it)");
  }
}

TEST(McapWriter, ClosesAChunkWhenItReachesChunkSizeBytes) {
  MemorySink sink;
  WriterOptions o;
  o.compression = Compression::kNone;
  o.chunk_size_bytes = 1024;
  o.chunk_duration_ns = 0;
  McapWriter w(sink, o);
  const auto s = w.add_schema("x", "protobuf", {});
  const auto ch = w.add_channel("/x", s, "protobuf", {});
  const Bytes payload(100, 0xAB);  // record = 9 + 22 + 100 = 131 bytes: 8 records reach 1048 >= 1024
  for (int i = 0; i < 80; ++i) ASSERT_TRUE(w.write_message(ch, i, i, i, payload).ok);
  EXPECT_EQ(w.chunk_count(), 10U);
  EXPECT_EQ(w.open_chunk_messages(), 0U);
  w.write_message(ch, 80, 80, 80, payload);
  EXPECT_EQ(w.open_chunk_messages(), 1U);
}

TEST(McapWriter, ClosesAChunkWhenItsMessagesSpanChunkDurationNs) {
  MemorySink sink;
  WriterOptions o;
  o.chunk_duration_ns = 1000;
  McapWriter w(sink, o);
  const auto ch = w.add_channel("/x", w.add_schema("x", "protobuf", {}), "protobuf", {});
  const Bytes payload(10, 1);
  for (int i = 0; i <= 10; ++i) w.write_message(ch, i, 100ULL * i, 0, payload);  // span 1000 at i=10
  EXPECT_EQ(w.chunk_count(), 1U);
  EXPECT_EQ(w.open_chunk_messages(), 0U);
}

TEST(McapWriter, RejectsOptionsOutOfRangeNamingTheField) {
  MemorySink sink;
  WriterOptions o;
  o.chunk_size_bytes = 10;
  try {
    McapWriter w(sink, o);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("chunk_size_bytes must be in [1024"), std::string::npos) << e.what();
  }
  EXPECT_THROW(parse_compression("gzip"), std::invalid_argument);
}

TEST(McapWriter, TurnsFailedWithTheSinkErrorWhenTheDiskIsFull) {
  MemorySink sink("full.mcap", 8192);
  WriterOptions o;
  o.compression = Compression::kNone;
  o.chunk_size_bytes = 2048;
  McapWriter w(sink, o);
  const auto ch = w.add_channel("/x", w.add_schema("x", "protobuf", {}), "protobuf", {});
  const Bytes payload(100, 2);
  IoStatus st;
  int i = 0;
  for (; i < 1000 && st.ok; ++i) st = w.write_message(ch, i, i, i, payload);
  EXPECT_FALSE(st.ok);
  EXPECT_NE(st.error.find("No space left on device"), std::string::npos) << st.error;
  EXPECT_NE(st.error.find("full.mcap"), std::string::npos);
  EXPECT_TRUE(w.failed());
  EXPECT_FALSE(w.close().ok);
  // What reached the "disk" is a readable prefix.
  Collect c;
  const auto r = scan_mcap(sink.bytes(), c);
  EXPECT_FALSE(r.complete);
  EXPECT_GT(c.msgs.size(), 0U);
  EXPECT_EQ(c.msgs.size() % 16, 0U);  // whole chunks only: 16 records of 131 bytes reach 2048
}

TEST(ScanMcap, ThrowsOnAFileThatIsNotMcap) {
  const Bytes junk{'h', 'e', 'l', 'l', 'o', 0, 0, 0, 0, 0};
  Collect c;
  EXPECT_THROW(scan_mcap(junk, c), FormatError);
}

// A crash is a file cut anywhere. Whatever the cut, recovery keeps exactly the messages of the
// chunks that lie wholly before it, and the result is a valid closed file.
TEST(Recover, KeepsExactlyTheChunksBeforeAnyCut) {
  MemorySink sink;
  WriterOptions o;
  o.compression = Compression::kZstd;
  o.chunk_size_bytes = 2048;
  McapWriter w(sink, o);
  const auto msgs = make_messages(300);
  write_all(w, msgs);
  ASSERT_TRUE(w.close().ok);
  Collect full;
  const auto rep = scan_mcap(sink.bytes(), full);
  ASSERT_TRUE(rep.complete);
  // Messages per chunk, in order (chunk i holds msgs [start_i, start_i + n_i)).
  std::vector<std::pair<std::uint64_t, std::uint64_t>> chunk_end_and_count;  // (end offset, cumulative msgs)
  std::uint64_t cumulative = 0;
  for (const auto& ci : rep.chunk_indexes) {
    std::uint64_t n = 0;
    for (const auto& m : full.msgs) n += (m.t >= ci.message_start_time_ns && m.t <= ci.message_end_time_ns);
    cumulative += n;
    chunk_end_and_count.emplace_back(ci.chunk_start_offset + ci.chunk_length, cumulative);
  }
  ASSERT_EQ(cumulative, 300U);
  const auto& bytes = sink.bytes();
  int checked = 0;
  for (std::size_t cut = 8; cut < bytes.size(); cut += 97) {
    const ByteView part(bytes.data(), cut);
    std::uint64_t expect = 0;
    for (const auto& [end, cum] : chunk_end_and_count) {
      if (end <= cut) expect = cum;
    }
    MemorySink out;
    RecoverReport rr;
    try {
      rr = recover_mcap(part, out);
    } catch (const FormatError&) {
      EXPECT_LT(cut, 8U + 9 + 8 + 31) << "only a cut inside the header may fail";  // header record
      continue;
    }
    ASSERT_TRUE(rr.output.ok) << rr.output.error;
    Collect got;
    const auto r2 = scan_mcap(out.bytes(), got);
    ASSERT_TRUE(r2.complete) << "cut " << cut << ": " << r2.problem;
    EXPECT_EQ(verify_indexes(out.bytes(), r2), "");
    ASSERT_EQ(got.msgs.size(), expect) << "cut at " << cut;
    EXPECT_TRUE(std::equal(got.msgs.begin(), got.msgs.end(), msgs.begin()));
    if (expect > 0) {
      EXPECT_EQ(got.channels.size(), 2U);  // channels precede the first chunk
    }
    EXPECT_EQ(rr.dropped_bytes, rr.source_bytes - rr.kept_bytes);
    ASSERT_FALSE(got.metadata.empty());
    EXPECT_EQ(got.metadata.back().name, "sintonia.recovery");
    ++checked;
  }
  EXPECT_GT(checked, 50);
}

TEST(Recover, StopsAtACorruptChunkAndKeepsEverythingBefore) {
  MemorySink sink;
  WriterOptions o;
  o.compression = Compression::kNone;  // so a flipped byte is not a decompression error first
  o.chunk_size_bytes = 2048;
  McapWriter w(sink, o);
  const auto msgs = make_messages(200);
  write_all(w, msgs);
  ASSERT_TRUE(w.close().ok);
  Collect full;
  const auto rep = scan_mcap(sink.bytes(), full);
  ASSERT_GE(rep.chunk_indexes.size(), 4U);
  Bytes damaged = sink.bytes();
  const auto& third = rep.chunk_indexes[2];
  damaged[third.chunk_start_offset + third.chunk_length - 5] ^= 0xFF;  // inside its records
  Collect c;
  const auto r = scan_mcap(damaged, c);
  EXPECT_FALSE(r.complete);
  EXPECT_NE(r.problem.find("chunk CRC mismatch"), std::string::npos) << r.problem;
  EXPECT_EQ(r.valid_end, third.chunk_start_offset);
  MemorySink out;
  const auto rr = recover_mcap(damaged, out);
  ASSERT_TRUE(rr.output.ok);
  Collect got;
  ASSERT_TRUE(scan_mcap(out.bytes(), got).complete);
  std::uint64_t before = 0;
  for (const auto& m : msgs) before += m.t <= rep.chunk_indexes[1].message_end_time_ns;
  EXPECT_EQ(got.msgs.size(), before);
}

TEST(ScanMcap, TreatsAnAbsurdChunkSizeAsCorruptionNotAnAllocation) {
  MemorySink sink;
  WriterOptions o;
  o.compression = Compression::kZstd;
  o.chunk_size_bytes = 2048;
  McapWriter w(sink, o);
  write_all(w, make_messages(100));
  ASSERT_TRUE(w.close().ok);
  Collect full;
  const auto rep = scan_mcap(sink.bytes(), full);
  Bytes b = sink.bytes();
  const auto& second = rep.chunk_indexes.at(1);
  b[second.chunk_start_offset + 9 + 16 + 7] = 0x7F;  // uncompressed_size's top byte
  Collect c;
  const auto r = scan_mcap(b, c);
  EXPECT_FALSE(r.complete);
  EXPECT_NE(r.problem.find("more than 1 GiB"), std::string::npos) << r.problem;
  EXPECT_EQ(r.valid_end, second.chunk_start_offset);
}

TEST(Recover, DetectsASectionCrcMismatchInAClosedFile) {
  MemorySink sink;
  McapWriter w(sink, WriterOptions{});
  write_all(w, make_messages(50));
  ASSERT_TRUE(w.close().ok);
  Bytes b = sink.bytes();
  b[22] ^= 0x01;  // inside the Header's profile string: only the data section CRC sees it
  Collect c;
  const auto r = scan_mcap(b, c);
  EXPECT_FALSE(r.complete);
  EXPECT_EQ(r.problem, "data section CRC mismatch");
}

}  // namespace
}  // namespace sintonia::recorder::mcap
