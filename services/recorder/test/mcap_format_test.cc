#include "sintonia/recorder/mcap_format.h"

#include <gtest/gtest.h>

#include <string>

namespace sintonia::recorder::mcap {
namespace {

ByteView view(const std::string& s) { return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()}; }

// Content of the single record in `b` after `skip` bytes.
ByteView content(const Bytes& b, std::size_t skip = 0) {
  return ByteView(b).subspan(skip + kRecordPrefixBytes);
}

TEST(Crc32, MatchesTheIsoHdlcCheckValue) {
  EXPECT_EQ(crc32(view("123456789")), 0xCBF43926U);
  EXPECT_EQ(crc32(view("")), 0U);
}

TEST(Crc32, CombineEqualsTheCrcOfTheConcatenation) {
  std::string a = "MCAP chunk prefix", b;
  for (int i = 0; i < 100000; ++i) b += static_cast<char>((i * 7919) & 0xFF);
  EXPECT_EQ(crc32_combine(crc32(view(a)), crc32(view(b)), b.size()), crc32(view(a + b)));
  EXPECT_EQ(crc32_combine(crc32(view(a)), 0, 0), crc32(view(a)));
  EXPECT_EQ(crc32_combine(0, crc32(view("x")), 1), crc32(view("x")));
}

TEST(Crc32, IsIncremental) {
  const std::string a = "The quick brown fox ", b = "jumps over the lazy dog";
  EXPECT_EQ(crc32(view(b), crc32(view(a))), crc32(view(a + b)));
  EXPECT_EQ(crc32(view(a + b)), 0x414FA339U);  // well-known value for this sentence
}

// The opcodes of the specification's record table (an earlier draft of this writer got 0x09..0x0F
// wrong; npm's @mcap/core caught it).
TEST(Opcode, MatchesTheSpecification) {
  EXPECT_EQ(static_cast<int>(Opcode::kAttachment), 0x09);
  EXPECT_EQ(static_cast<int>(Opcode::kAttachmentIndex), 0x0A);
  EXPECT_EQ(static_cast<int>(Opcode::kStatistics), 0x0B);
  EXPECT_EQ(static_cast<int>(Opcode::kMetadata), 0x0C);
  EXPECT_EQ(static_cast<int>(Opcode::kMetadataIndex), 0x0D);
  EXPECT_EQ(static_cast<int>(Opcode::kSummaryOffset), 0x0E);
  EXPECT_EQ(static_cast<int>(Opcode::kDataEnd), 0x0F);
  Bytes b;
  RecordEncoder(b).data_end(0x12345678);
  EXPECT_EQ(b, (Bytes{0x0F, 4, 0, 0, 0, 0, 0, 0, 0, 0x78, 0x56, 0x34, 0x12}));
}

TEST(RecordEncoder, MessageHasTheSpecifiedLayout) {
  Bytes b;
  const std::uint8_t payload[3] = {7, 8, 9};
  const auto n = RecordEncoder(b).message({0x0102, 0x03040506, 0x1112131415161718ULL, 42, payload});
  ASSERT_EQ(n, 9U + 2 + 4 + 8 + 8 + 3);
  EXPECT_EQ(b[0], 0x05);
  EXPECT_EQ(b[1], 25);  // content length, little-endian
  EXPECT_EQ(b[9], 0x02);
  EXPECT_EQ(b[10], 0x01);
  EXPECT_EQ(b[11], 0x06);
  EXPECT_EQ(b[15], 0x18);
  EXPECT_EQ(b[22], 0x11);
  const auto m = parse_message(content(b));
  EXPECT_EQ(m.channel_id, 0x0102);
  EXPECT_EQ(m.sequence, 0x03040506U);
  EXPECT_EQ(m.log_time_ns, 0x1112131415161718ULL);
  EXPECT_EQ(m.publish_time_ns, 42U);
  ASSERT_EQ(m.data.size(), 3U);
  EXPECT_EQ(m.data[2], 9);
}

TEST(RecordEncoder, RoundTripsEveryRecordType) {
  {
    Bytes b;
    RecordEncoder(b).schema({3, "pkg.Msg", "protobuf", {1, 2, 3}});
    const auto s = parse_schema(content(b));
    EXPECT_EQ(s.id, 3);
    EXPECT_EQ(s.name, "pkg.Msg");
    EXPECT_EQ(s.encoding, "protobuf");
    EXPECT_EQ(s.data, (Bytes{1, 2, 3}));
  }
  {
    Bytes b;
    RecordEncoder(b).channel({4, 3, "/a/b", "protobuf", {{"k", "v"}, {"x", "yz"}}});
    const auto c = parse_channel(content(b));
    EXPECT_EQ(c.id, 4);
    EXPECT_EQ(c.schema_id, 3);
    EXPECT_EQ(c.topic, "/a/b");
    EXPECT_EQ(c.metadata.at("x"), "yz");
  }
  {
    Bytes b;
    ChunkIndex ci{1, 2, 3, 4, {{0, 100}, {5, 200}}, 6, "zstd", 7, 8};
    RecordEncoder(b).chunk_index(ci);
    const auto r = parse_chunk_index(content(b));
    EXPECT_EQ(r.chunk_start_offset, 3U);
    EXPECT_EQ(r.message_index_offsets.at(5), 200U);
    EXPECT_EQ(r.message_index_length, 6U);
    EXPECT_EQ(r.compression, "zstd");
    EXPECT_EQ(r.uncompressed_size, 8U);
  }
  {
    Bytes b;
    Statistics st;
    st.message_count = 10;
    st.schema_count = 2;
    st.channel_count = 3;
    st.chunk_count = 4;
    st.message_start_time_ns = 5;
    st.message_end_time_ns = 6;
    st.channel_message_counts = {{0, 4}, {1, 6}};
    RecordEncoder(b).statistics(st);
    const auto r = parse_statistics(content(b));
    EXPECT_EQ(r.message_count, 10U);
    EXPECT_EQ(r.schema_count, 2);
    EXPECT_EQ(r.channel_message_counts.at(1), 6U);
  }
  {
    Bytes b;
    RecordEncoder(b).message_index({2, {{10, 0}, {11, 40}}});
    const auto r = parse_message_index(content(b));
    ASSERT_EQ(r.entries.size(), 2U);
    EXPECT_EQ(r.entries[1].second, 40U);
  }
}

TEST(ByteReader, ThrowsFormatErrorOnOverrun) {
  const Bytes b{1, 2, 3};
  ByteReader r(b);
  EXPECT_THROW(r.u32(), FormatError);
}

}  // namespace
}  // namespace sintonia::recorder::mcap

#include <google/protobuf/api.pb.h>
#include <google/protobuf/descriptor.pb.h>

#include "sintonia/recorder/protobuf_schema.h"
#include "recording.pb.h"

namespace sintonia::recorder {
namespace {

// MCAP's protobuf profile: the schema must carry the message's file and all its dependencies.
TEST(FileDescriptorSet, HoldsDependenciesBeforeDependantsAndBuildsAPool) {
  const auto bytes = file_descriptor_set(google::protobuf::Api::descriptor());
  google::protobuf::FileDescriptorSet set;
  ASSERT_TRUE(set.ParseFromArray(bytes.data(), static_cast<int>(bytes.size())));
  std::vector<std::string> names;
  for (const auto& f : set.file()) names.push_back(f.name());
  EXPECT_EQ(names, (std::vector<std::string>{"google/protobuf/source_context.proto", "google/protobuf/any.proto",
                                             "google/protobuf/type.proto", "google/protobuf/api.proto"}));
  google::protobuf::DescriptorPool pool;
  for (const auto& f : set.file()) ASSERT_NE(pool.BuildFile(f), nullptr) << f.name();
  EXPECT_NE(pool.FindMessageTypeByName("google.protobuf.Api"), nullptr);
}

TEST(FileDescriptorSet, OfTheRecordingSchemaNamesItsMessages) {
  const auto bytes = file_descriptor_set(recording::Sample::descriptor());
  google::protobuf::FileDescriptorSet set;
  ASSERT_TRUE(set.ParseFromArray(bytes.data(), static_cast<int>(bytes.size())));
  ASSERT_EQ(set.file_size(), 1);
  EXPECT_EQ(set.file(0).name(), "recording.proto");
  EXPECT_EQ(set.file(0).package(), "sintonia.recording");
  google::protobuf::DescriptorPool pool;
  ASSERT_NE(pool.BuildFile(set.file(0)), nullptr);
  EXPECT_NE(pool.FindMessageTypeByName("sintonia.recording.StreamGap"), nullptr);
}

}  // namespace
}  // namespace sintonia::recorder
