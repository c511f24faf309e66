// MCAP records, their binary encoding and a CRC-32, per the public specification (mcap.dev/spec).
//
// File layout: <Magic><Header><Data section>[<Summary section>][<Summary Offset section>]<Footer><Magic>.
// A record is <opcode u8><content length u64><content>; integers are little-endian; a string is
// <u32 length><bytes>; a map or array carries a u32 byte-length prefix.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <map>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace sintonia::recorder::mcap {

using Bytes = std::vector<std::uint8_t>;
using ByteView = std::span<const std::uint8_t>;

/// Leading and trailing magic: 0x89 "MCAP" '0' "\r\n" (major version 0).
inline constexpr std::array<std::uint8_t, 8> kMagic = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};

/// Size of a record's opcode and content-length prefix.
inline constexpr std::size_t kRecordPrefixBytes = 9;

/// Record opcodes, as numbered by the specification (mcap.dev/spec, "Records").
enum class Opcode : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kAttachment = 0x09,
  kAttachmentIndex = 0x0A,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

/// Thrown by the parsers when bytes do not form the record they claim to be.
class FormatError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// CRC-32 (ISO-HDLC: reflected polynomial 0xEDB88320, init and final xor 0xFFFFFFFF), the CRC the
/// specification uses everywhere. Incremental: crc32(b, crc32(a)) == crc32(a ++ b).
/// crc32("123456789") == 0xCBF43926.
std::uint32_t crc32(ByteView data, std::uint32_t previous = 0);

/// crc32(a ++ b) from crc32(a), crc32(b) and the length of b, in O(log len_b). Both are zlib's.
std::uint32_t crc32_combine(std::uint32_t crc_a, std::uint32_t crc_b, std::uint64_t len_b);

struct Header {
  std::string profile;  // "protobuf" for this project
  std::string library;
};

struct Footer {
  std::uint64_t summary_start = 0;         // 0: no summary section
  std::uint64_t summary_offset_start = 0;  // 0: no summary offset section
  std::uint32_t summary_crc = 0;           // CRC of summary start .. end of summary_offset_start
};

struct Schema {
  std::uint16_t id = 0;  // > 0; 0 is reserved for "no schema"
  std::string name;
  std::string encoding;  // "protobuf"
  Bytes data;            // a serialized google.protobuf.FileDescriptorSet for "protobuf"
};

struct Channel {
  std::uint16_t id = 0;
  std::uint16_t schema_id = 0;
  std::string topic;
  std::string message_encoding;  // "protobuf"
  std::map<std::string, std::string> metadata;
};

/// A message whose payload is viewed, not owned (points into a chunk buffer or the caller's data).
struct MessageView {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time_ns = 0;
  std::uint64_t publish_time_ns = 0;
  ByteView data;
};

struct ChunkHeader {
  std::uint64_t message_start_time_ns = 0;
  std::uint64_t message_end_time_ns = 0;
  std::uint64_t uncompressed_size = 0;
  std::uint32_t uncompressed_crc = 0;  // 0: not available
  std::string compression;            // "", "zstd" or "lz4"
  ByteView records;                    // compressed records
};

struct MessageIndex {
  std::uint16_t channel_id = 0;
  /// (log_time_ns, offset of the Message record within the uncompressed chunk records).
  std::vector<std::pair<std::uint64_t, std::uint64_t>> entries;
};

struct ChunkIndex {
  std::uint64_t message_start_time_ns = 0;
  std::uint64_t message_end_time_ns = 0;
  std::uint64_t chunk_start_offset = 0;  // file offset of the Chunk record's opcode
  std::uint64_t chunk_length = 0;        // whole Chunk record, prefix included
  std::map<std::uint16_t, std::uint64_t> message_index_offsets;  // file offsets
  std::uint64_t message_index_length = 0;  // all MessageIndex records after the chunk
  std::string compression;
  std::uint64_t compressed_size = 0;
  std::uint64_t uncompressed_size = 0;
};

struct Metadata {
  std::string name;
  std::map<std::string, std::string> metadata;
};

struct MetadataIndex {
  std::uint64_t offset = 0;
  std::uint64_t length = 0;
  std::string name;
};

struct Statistics {
  std::uint64_t message_count = 0;
  std::uint16_t schema_count = 0;
  std::uint32_t channel_count = 0;
  std::uint32_t attachment_count = 0;
  std::uint32_t metadata_count = 0;
  std::uint32_t chunk_count = 0;
  std::uint64_t message_start_time_ns = 0;
  std::uint64_t message_end_time_ns = 0;
  std::map<std::uint16_t, std::uint64_t> channel_message_counts;
};

struct SummaryOffset {
  Opcode group_opcode = Opcode::kSchema;
  std::uint64_t group_start = 0;
  std::uint64_t group_length = 0;
};

/// Appends encoded records to a byte buffer. Each append returns the number of bytes it added
/// (prefix included).
class RecordEncoder {
 public:
  explicit RecordEncoder(Bytes& out) : out_(out) {}

  std::size_t magic();
  std::size_t header(const Header& h);
  std::size_t footer(const Footer& f);
  std::size_t schema(const Schema& s);
  std::size_t channel(const Channel& c);
  std::size_t message(const MessageView& m);
  std::size_t chunk(const ChunkHeader& c);
  std::size_t message_index(const MessageIndex& m);
  std::size_t chunk_index(const ChunkIndex& c);
  std::size_t metadata(const Metadata& m);
  std::size_t metadata_index(const MetadataIndex& m);
  std::size_t data_end(std::uint32_t data_section_crc);
  std::size_t statistics(const Statistics& s);
  std::size_t summary_offset(const SummaryOffset& s);

 private:
  std::size_t begin(Opcode op);           // writes the prefix with a placeholder length
  std::size_t end(std::size_t start);     // patches the length; returns the record size
  void u8(std::uint8_t v) { out_.push_back(v); }
  void u16(std::uint16_t v);
  void u32(std::uint32_t v);
  void u64(std::uint64_t v);
  void str(const std::string& s);
  void bytes32(ByteView b);
  void string_map(const std::map<std::string, std::string>& m);

  Bytes& out_;
};

/// Bounds-checked little-endian reader over a byte view; throws FormatError on overrun.
class ByteReader {
 public:
  explicit ByteReader(ByteView data) : data_(data) {}
  std::uint8_t u8();
  std::uint16_t u16();
  std::uint32_t u32();
  std::uint64_t u64();
  std::string str();
  ByteView bytes(std::size_t n);
  std::size_t remaining() const { return data_.size() - pos_; }
  std::size_t position() const { return pos_; }

 private:
  void need(std::size_t n) const;
  ByteView data_;
  std::size_t pos_ = 0;
};

/// Record content parsers (content = the bytes after the 9-byte prefix). Throw FormatError.
Header parse_header(ByteView content);
Footer parse_footer(ByteView content);
Schema parse_schema(ByteView content);
Channel parse_channel(ByteView content);
MessageView parse_message(ByteView content);
ChunkHeader parse_chunk(ByteView content);
MessageIndex parse_message_index(ByteView content);
ChunkIndex parse_chunk_index(ByteView content);
Metadata parse_metadata(ByteView content);
MetadataIndex parse_metadata_index(ByteView content);
std::uint32_t parse_data_end(ByteView content);
Statistics parse_statistics(ByteView content);
SummaryOffset parse_summary_offset(ByteView content);

}  // namespace sintonia::recorder::mcap
