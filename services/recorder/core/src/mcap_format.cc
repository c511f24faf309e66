#include "sintonia/recorder/mcap_format.h"

#include <zlib.h>

#include <cstring>

namespace sintonia::recorder::mcap {

// zlib's CRC-32 is the same polynomial and bit order; crc32_z takes a size_t length.
std::uint32_t crc32(ByteView data, std::uint32_t previous) {
  return static_cast<std::uint32_t>(::crc32_z(previous, data.data(), data.size()));
}

std::uint32_t crc32_combine(std::uint32_t crc_a, std::uint32_t crc_b, std::uint64_t len_b) {
  return static_cast<std::uint32_t>(::crc32_combine64(crc_a, crc_b, static_cast<z_off64_t>(len_b)));
}

// ---- encoding ----

void RecordEncoder::u16(std::uint16_t v) {
  for (int i = 0; i < 2; ++i) out_.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
void RecordEncoder::u32(std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out_.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
void RecordEncoder::u64(std::uint64_t v) {
  for (int i = 0; i < 8; ++i) out_.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
void RecordEncoder::str(const std::string& s) {
  u32(static_cast<std::uint32_t>(s.size()));
  out_.insert(out_.end(), s.begin(), s.end());
}
void RecordEncoder::bytes32(ByteView b) {
  u32(static_cast<std::uint32_t>(b.size()));
  out_.insert(out_.end(), b.begin(), b.end());
}
void RecordEncoder::string_map(const std::map<std::string, std::string>& m) {
  std::uint32_t n = 0;
  for (const auto& [k, v] : m) n += static_cast<std::uint32_t>(8 + k.size() + v.size());
  u32(n);
  for (const auto& [k, v] : m) {
    str(k);
    str(v);
  }
}

std::size_t RecordEncoder::begin(Opcode op) {
  const std::size_t start = out_.size();
  u8(static_cast<std::uint8_t>(op));
  u64(0);
  return start;
}

std::size_t RecordEncoder::end(std::size_t start) {
  const std::uint64_t len = out_.size() - start - kRecordPrefixBytes;
  for (int i = 0; i < 8; ++i) out_[start + 1 + i] = static_cast<std::uint8_t>(len >> (8 * i));
  return out_.size() - start;
}

std::size_t RecordEncoder::magic() {
  out_.insert(out_.end(), kMagic.begin(), kMagic.end());
  return kMagic.size();
}

std::size_t RecordEncoder::header(const Header& h) {
  const auto s = begin(Opcode::kHeader);
  str(h.profile);
  str(h.library);
  return end(s);
}

std::size_t RecordEncoder::footer(const Footer& f) {
  const auto s = begin(Opcode::kFooter);
  u64(f.summary_start);
  u64(f.summary_offset_start);
  u32(f.summary_crc);
  return end(s);
}

std::size_t RecordEncoder::schema(const Schema& sc) {
  const auto s = begin(Opcode::kSchema);
  u16(sc.id);
  str(sc.name);
  str(sc.encoding);
  bytes32(sc.data);
  return end(s);
}

std::size_t RecordEncoder::channel(const Channel& c) {
  const auto s = begin(Opcode::kChannel);
  u16(c.id);
  u16(c.schema_id);
  str(c.topic);
  str(c.message_encoding);
  string_map(c.metadata);
  return end(s);
}

std::size_t RecordEncoder::message(const MessageView& m) {
  // Hot path: one resize and memcpy instead of per-byte pushes.
  const std::size_t start = out_.size();
  const std::uint64_t len = 2 + 4 + 8 + 8 + m.data.size();
  out_.resize(start + kRecordPrefixBytes + len);
  std::uint8_t* p = out_.data() + start;
  p[0] = static_cast<std::uint8_t>(Opcode::kMessage);
  std::memcpy(p + 1, &len, 8);
  std::memcpy(p + 9, &m.channel_id, 2);
  std::memcpy(p + 11, &m.sequence, 4);
  std::memcpy(p + 15, &m.log_time_ns, 8);
  std::memcpy(p + 23, &m.publish_time_ns, 8);
  if (!m.data.empty()) std::memcpy(p + 31, m.data.data(), m.data.size());
  return kRecordPrefixBytes + len;
}

std::size_t RecordEncoder::chunk(const ChunkHeader& c) {
  const auto s = begin(Opcode::kChunk);
  u64(c.message_start_time_ns);
  u64(c.message_end_time_ns);
  u64(c.uncompressed_size);
  u32(c.uncompressed_crc);
  str(c.compression);
  u64(c.records.size());
  out_.insert(out_.end(), c.records.begin(), c.records.end());
  return end(s);
}

std::size_t RecordEncoder::message_index(const MessageIndex& m) {
  const auto s = begin(Opcode::kMessageIndex);
  u16(m.channel_id);
  u32(static_cast<std::uint32_t>(m.entries.size() * 16));
  for (const auto& [t, o] : m.entries) {
    u64(t);
    u64(o);
  }
  return end(s);
}

std::size_t RecordEncoder::chunk_index(const ChunkIndex& c) {
  const auto s = begin(Opcode::kChunkIndex);
  u64(c.message_start_time_ns);
  u64(c.message_end_time_ns);
  u64(c.chunk_start_offset);
  u64(c.chunk_length);
  u32(static_cast<std::uint32_t>(c.message_index_offsets.size() * 10));
  for (const auto& [id, off] : c.message_index_offsets) {
    u16(id);
    u64(off);
  }
  u64(c.message_index_length);
  str(c.compression);
  u64(c.compressed_size);
  u64(c.uncompressed_size);
  return end(s);
}

std::size_t RecordEncoder::metadata(const Metadata& m) {
  const auto s = begin(Opcode::kMetadata);
  str(m.name);
  string_map(m.metadata);
  return end(s);
}

std::size_t RecordEncoder::metadata_index(const MetadataIndex& m) {
  const auto s = begin(Opcode::kMetadataIndex);
  u64(m.offset);
  u64(m.length);
  str(m.name);
  return end(s);
}

std::size_t RecordEncoder::data_end(std::uint32_t data_section_crc) {
  const auto s = begin(Opcode::kDataEnd);
  u32(data_section_crc);
  return end(s);
}

std::size_t RecordEncoder::statistics(const Statistics& st) {
  const auto s = begin(Opcode::kStatistics);
  u64(st.message_count);
  u16(st.schema_count);
  u32(st.channel_count);
  u32(st.attachment_count);
  u32(st.metadata_count);
  u32(st.chunk_count);
  u64(st.message_start_time_ns);
  u64(st.message_end_time_ns);
  u32(static_cast<std::uint32_t>(st.channel_message_counts.size() * 10));
  for (const auto& [id, n] : st.channel_message_counts) {
    u16(id);
    u64(n);
  }
  return end(s);
}

std::size_t RecordEncoder::summary_offset(const SummaryOffset& so) {
  const auto s = begin(Opcode::kSummaryOffset);
  u8(static_cast<std::uint8_t>(so.group_opcode));
  u64(so.group_start);
  u64(so.group_length);
  return end(s);
}

// ---- decoding ----

void ByteReader::need(std::size_t n) const {
  if (n > data_.size() - pos_) {
    throw FormatError("record truncated: needs " + std::to_string(n) + " bytes at offset " +
                      std::to_string(pos_) + ", has " + std::to_string(data_.size() - pos_));
  }
}
std::uint8_t ByteReader::u8() {
  need(1);
  return data_[pos_++];
}
std::uint16_t ByteReader::u16() {
  need(2);
  std::uint16_t v = 0;
  std::memcpy(&v, data_.data() + pos_, 2);
  pos_ += 2;
  return v;
}
std::uint32_t ByteReader::u32() {
  need(4);
  std::uint32_t v = 0;
  std::memcpy(&v, data_.data() + pos_, 4);
  pos_ += 4;
  return v;
}
std::uint64_t ByteReader::u64() {
  need(8);
  std::uint64_t v = 0;
  std::memcpy(&v, data_.data() + pos_, 8);
  pos_ += 8;
  return v;
}
ByteView ByteReader::bytes(std::size_t n) {
  need(n);
  ByteView v = data_.subspan(pos_, n);
  pos_ += n;
  return v;
}
std::string ByteReader::str() {
  const auto n = u32();
  const auto b = bytes(n);
  return std::string(b.begin(), b.end());
}

namespace {
std::map<std::string, std::string> read_string_map(ByteReader& r) {
  const auto n = r.u32();
  ByteReader m(r.bytes(n));
  std::map<std::string, std::string> out;
  while (m.remaining() > 0) {
    auto k = m.str();
    out[k] = m.str();
  }
  return out;
}
}  // namespace

Header parse_header(ByteView content) {
  ByteReader r(content);
  Header h;
  h.profile = r.str();
  h.library = r.str();
  return h;
}

Footer parse_footer(ByteView content) {
  ByteReader r(content);
  Footer f;
  f.summary_start = r.u64();
  f.summary_offset_start = r.u64();
  f.summary_crc = r.u32();
  return f;
}

Schema parse_schema(ByteView content) {
  ByteReader r(content);
  Schema s;
  s.id = r.u16();
  s.name = r.str();
  s.encoding = r.str();
  const auto n = r.u32();
  const auto b = r.bytes(n);
  s.data.assign(b.begin(), b.end());
  return s;
}

Channel parse_channel(ByteView content) {
  ByteReader r(content);
  Channel c;
  c.id = r.u16();
  c.schema_id = r.u16();
  c.topic = r.str();
  c.message_encoding = r.str();
  c.metadata = read_string_map(r);
  return c;
}

MessageView parse_message(ByteView content) {
  ByteReader r(content);
  MessageView m;
  m.channel_id = r.u16();
  m.sequence = r.u32();
  m.log_time_ns = r.u64();
  m.publish_time_ns = r.u64();
  m.data = r.bytes(r.remaining());
  return m;
}

ChunkHeader parse_chunk(ByteView content) {
  ByteReader r(content);
  ChunkHeader c;
  c.message_start_time_ns = r.u64();
  c.message_end_time_ns = r.u64();
  c.uncompressed_size = r.u64();
  c.uncompressed_crc = r.u32();
  c.compression = r.str();
  const auto n = r.u64();
  c.records = r.bytes(n);
  return c;
}

MessageIndex parse_message_index(ByteView content) {
  ByteReader r(content);
  MessageIndex m;
  m.channel_id = r.u16();
  const auto n = r.u32();
  ByteReader e(r.bytes(n));
  while (e.remaining() > 0) {
    const auto t = e.u64();
    m.entries.emplace_back(t, e.u64());
  }
  return m;
}

ChunkIndex parse_chunk_index(ByteView content) {
  ByteReader r(content);
  ChunkIndex c;
  c.message_start_time_ns = r.u64();
  c.message_end_time_ns = r.u64();
  c.chunk_start_offset = r.u64();
  c.chunk_length = r.u64();
  const auto n = r.u32();
  ByteReader e(r.bytes(n));
  while (e.remaining() > 0) {
    const auto id = e.u16();
    c.message_index_offsets[id] = e.u64();
  }
  c.message_index_length = r.u64();
  c.compression = r.str();
  c.compressed_size = r.u64();
  c.uncompressed_size = r.u64();
  return c;
}

Metadata parse_metadata(ByteView content) {
  ByteReader r(content);
  Metadata m;
  m.name = r.str();
  m.metadata = read_string_map(r);
  return m;
}

MetadataIndex parse_metadata_index(ByteView content) {
  ByteReader r(content);
  MetadataIndex m;
  m.offset = r.u64();
  m.length = r.u64();
  m.name = r.str();
  return m;
}

std::uint32_t parse_data_end(ByteView content) {
  ByteReader r(content);
  return r.u32();
}

Statistics parse_statistics(ByteView content) {
  ByteReader r(content);
  Statistics s;
  s.message_count = r.u64();
  s.schema_count = r.u16();
  s.channel_count = r.u32();
  s.attachment_count = r.u32();
  s.metadata_count = r.u32();
  s.chunk_count = r.u32();
  s.message_start_time_ns = r.u64();
  s.message_end_time_ns = r.u64();
  const auto n = r.u32();
  ByteReader e(r.bytes(n));
  while (e.remaining() > 0) {
    const auto id = e.u16();
    s.channel_message_counts[id] = e.u64();
  }
  return s;
}

SummaryOffset parse_summary_offset(ByteView content) {
  ByteReader r(content);
  SummaryOffset s;
  s.group_opcode = static_cast<Opcode>(r.u8());
  s.group_start = r.u64();
  s.group_length = r.u64();
  return s;
}

}  // namespace sintonia::recorder::mcap
