#include "sintonia/recorder/mcap_reader.h"

#include <algorithm>
#include <cstring>

#include "sintonia/recorder/compression.h"

namespace sintonia::recorder::mcap {
namespace {

struct RawRecord {
  Opcode op;
  ByteView content;
  std::uint64_t size;  // prefix included
};

// Reads the record at `pos`, or returns nullopt with `why` if it does not fit in `data`.
std::optional<RawRecord> raw_record(ByteView data, std::uint64_t pos, std::string& why) {
  // pos comes from the file (indexes, offsets): past the end it must not wrap the subtraction.
  if (pos > data.size() || data.size() - pos < kRecordPrefixBytes) {
    why = "torn record prefix at offset " + std::to_string(pos);
    return std::nullopt;
  }
  std::uint64_t len = 0;
  std::memcpy(&len, data.data() + pos + 1, 8);
  if (len > data.size() - pos - kRecordPrefixBytes) {
    why = "torn record at offset " + std::to_string(pos) + " (opcode " +
          std::to_string(data[pos]) + ", length " + std::to_string(len) + ", only " +
          std::to_string(data.size() - pos - kRecordPrefixBytes) + " bytes left)";
    return std::nullopt;
  }
  return RawRecord{static_cast<Opcode>(data[pos]), data.subspan(pos + kRecordPrefixBytes, len),
                   kRecordPrefixBytes + len};
}

// Parses the records inside a decompressed chunk. Throws FormatError.
void visit_chunk_records(ByteView records, RecordVisitor& v, ScanReport& rep) {
  std::uint64_t pos = 0;
  std::string why;
  while (pos < records.size()) {
    auto r = raw_record(records, pos, why);
    if (!r) throw FormatError("inside chunk: " + why);
    switch (r->op) {
      case Opcode::kSchema:
        v.on_schema(parse_schema(r->content));
        break;
      case Opcode::kChannel:
        v.on_channel(parse_channel(r->content));
        break;
      case Opcode::kMessage:
        v.on_message(parse_message(r->content));
        ++rep.message_count;
        break;
      default:
        break;  // unknown records are skipped, per the specification
    }
    pos += r->size;
  }
}

}  // namespace

ScanReport scan_mcap(ByteView file, RecordVisitor& v) {
  ScanReport rep;
  rep.file_size = file.size();
  if (file.size() < kMagic.size() || !std::equal(kMagic.begin(), kMagic.end(), file.begin())) {
    throw FormatError("not an MCAP file: missing leading magic");
  }
  std::uint64_t pos = kMagic.size();
  std::string why;
  {
    auto r = raw_record(file, pos, why);
    if (!r || r->op != Opcode::kHeader) throw FormatError("not an MCAP file: no Header record");
    rep.header = parse_header(r->content);
    pos += r->size;
  }
  rep.valid_end = pos;

  Bytes chunk_buf;
  bool data_end = false;
  while (!data_end) {
    if (pos == file.size()) {
      rep.problem = "file ends without DataEnd/Footer (never closed) at offset " + std::to_string(pos);
      return rep;
    }
    auto r = raw_record(file, pos, why);
    if (!r) {
      rep.problem = why;
      return rep;
    }
    try {
      switch (r->op) {
        case Opcode::kSchema:
          v.on_schema(parse_schema(r->content));
          break;
        case Opcode::kChannel:
          v.on_channel(parse_channel(r->content));
          break;
        case Opcode::kMessage:
          v.on_message(parse_message(r->content));
          ++rep.message_count;
          break;
        case Opcode::kMetadata:
          v.on_metadata(parse_metadata(r->content));
          ++rep.metadata_count;
          break;
        case Opcode::kChunk: {
          const ChunkHeader c = parse_chunk(r->content);
          decompress(c.compression, c.records, c.uncompressed_size, chunk_buf);
          if (c.uncompressed_crc != 0 && crc32(chunk_buf) != c.uncompressed_crc) {
            throw FormatError("chunk CRC mismatch");
          }
          rep.compressions.insert(c.compression);
          visit_chunk_records(chunk_buf, v, rep);
          ++rep.chunk_count;
          break;
        }
        case Opcode::kDataEnd: {
          const std::uint32_t crc = parse_data_end(r->content);
          rep.data_crc_present = crc != 0;
          rep.data_crc_ok = crc == 0 || crc == crc32(file.subspan(0, pos));
          data_end = true;
          break;
        }
        case Opcode::kFooter:
          rep.problem = "Footer without DataEnd at offset " + std::to_string(pos);
          return rep;
        default:
          break;  // MessageIndex, Attachment, unknown: nothing to deliver
      }
    } catch (const FormatError& e) {
      rep.problem = std::string("corrupt record at offset ") + std::to_string(pos) + ": " + e.what();
      return rep;
    }
    pos += r->size;
    if (!data_end) rep.valid_end = pos;
  }
  if (!rep.data_crc_ok) {
    rep.problem = "data section CRC mismatch";
    return rep;
  }

  // Summary and summary offset sections, then the footer.
  const std::uint64_t summary_start = pos;
  while (true) {
    auto r = raw_record(file, pos, why);
    if (!r) {
      rep.problem = "summary: " + why;
      return rep;
    }
    try {
      if (r->op == Opcode::kFooter) {
        const Footer f = parse_footer(r->content);
        if (file.size() - pos - r->size != kMagic.size() ||
            !std::equal(kMagic.begin(), kMagic.end(), file.end() - kMagic.size())) {
          rep.problem = "no trailing magic after the Footer";
          return rep;
        }
        if (f.summary_start != 0 && f.summary_start != summary_start) {
          rep.problem = "Footer summary_start " + std::to_string(f.summary_start) +
                        " does not match the summary at " + std::to_string(summary_start);
          return rep;
        }
        const std::uint32_t crc = crc32(file.subspan(summary_start, pos + kRecordPrefixBytes + 16 - summary_start));
        rep.summary_crc_ok = f.summary_crc == 0 || f.summary_crc == crc;
        if (!rep.summary_crc_ok) {
          rep.problem = "summary CRC mismatch";
          return rep;
        }
        rep.complete = true;
        return rep;
      }
      switch (r->op) {
        case Opcode::kSchema:
          parse_schema(r->content);
          ++rep.summary_schema_count;
          break;
        case Opcode::kChannel:
          parse_channel(r->content);
          ++rep.summary_channel_count;
          break;
        case Opcode::kStatistics:
          rep.statistics = parse_statistics(r->content);
          break;
        case Opcode::kChunkIndex:
          rep.chunk_indexes.push_back(parse_chunk_index(r->content));
          break;
        case Opcode::kMetadataIndex:
          rep.metadata_indexes.push_back(parse_metadata_index(r->content));
          break;
        default:
          break;
      }
    } catch (const FormatError& e) {
      rep.problem = std::string("corrupt summary record at offset ") + std::to_string(pos) + ": " + e.what();
      return rep;
    }
    pos += r->size;
  }
}

std::string verify_indexes(ByteView file, const ScanReport& report) {
  if (!report.complete) return "file is not complete: " + report.problem;
  std::string why;
  Bytes buf;
  for (const auto& ci : report.chunk_indexes) {
    const std::string at = "chunk index at " + std::to_string(ci.chunk_start_offset) + ": ";
    if (ci.chunk_start_offset >= file.size()) return at + "offset past the end";
    auto r = raw_record(file, ci.chunk_start_offset, why);
    if (!r || r->op != Opcode::kChunk) return at + "no Chunk record there";
    if (r->size != ci.chunk_length) return at + "chunk_length differs from the record";
    const ChunkHeader c = parse_chunk(r->content);
    if (c.records.size() != ci.compressed_size || c.uncompressed_size != ci.uncompressed_size ||
        c.compression != ci.compression) {
      return at + "sizes or compression differ from the chunk";
    }
    decompress(c.compression, c.records, c.uncompressed_size, buf);
    std::uint64_t index_bytes = 0;
    for (const auto& [channel, off] : ci.message_index_offsets) {
      auto m = raw_record(file, off, why);
      if (!m || m->op != Opcode::kMessageIndex) return at + "no MessageIndex at " + std::to_string(off);
      index_bytes += m->size;
      const MessageIndex mi = parse_message_index(m->content);
      if (mi.channel_id != channel) return at + "MessageIndex of the wrong channel";
      for (const auto& [t, o] : mi.entries) {
        auto msg = raw_record(buf, o, why);
        if (!msg || msg->op != Opcode::kMessage) return at + "index entry not at a Message";
        const MessageView mv = parse_message(msg->content);
        if (mv.channel_id != channel || mv.log_time_ns != t) return at + "index entry mismatch";
      }
    }
    if (index_bytes != ci.message_index_length) return at + "message_index_length mismatch";
  }
  return "";
}

IndexedMcap open_indexed(ByteView file) {
  constexpr std::size_t kFooterRecord = kRecordPrefixBytes + 20;
  if (file.size() < 2 * kMagic.size() + kFooterRecord ||
      !std::equal(kMagic.begin(), kMagic.end(), file.begin())) {
    throw FormatError("not an MCAP file: missing leading magic");
  }
  if (!std::equal(kMagic.begin(), kMagic.end(), file.end() - kMagic.size())) {
    throw FormatError("no trailing magic: the file was not closed (recover it)");
  }
  IndexedMcap ix;
  std::string why;
  auto header = raw_record(file, kMagic.size(), why);
  if (!header || header->op != Opcode::kHeader) throw FormatError("not an MCAP file: no Header record");
  ix.header = parse_header(header->content);
  const std::uint64_t footer_at = file.size() - kMagic.size() - kFooterRecord;
  auto footer = raw_record(file, footer_at, why);
  if (!footer || footer->op != Opcode::kFooter) throw FormatError("no Footer before the trailing magic");
  ix.footer = parse_footer(footer->content);
  if (ix.footer.summary_start == 0) throw FormatError("the file has no summary section");
  if (ix.footer.summary_start > footer_at) throw FormatError("Footer summary_start points past the footer");
  if (ix.footer.summary_crc != 0) {
    const auto crc = crc32(file.subspan(ix.footer.summary_start, footer_at + kRecordPrefixBytes + 16 - ix.footer.summary_start));
    if (crc != ix.footer.summary_crc) throw FormatError("summary CRC mismatch");
  }
  for (std::uint64_t pos = ix.footer.summary_start; pos < footer_at;) {
    auto r = raw_record(ByteView(file.data(), footer_at), pos, why);
    if (!r) throw FormatError("summary: " + why);
    switch (r->op) {
      case Opcode::kSchema: {
        auto sc = parse_schema(r->content);
        ix.schemas[sc.id] = std::move(sc);
        break;
      }
      case Opcode::kChannel: {
        auto c = parse_channel(r->content);
        ix.channels[c.id] = std::move(c);
        break;
      }
      case Opcode::kStatistics:
        ix.statistics = parse_statistics(r->content);
        break;
      case Opcode::kChunkIndex:
        ix.chunk_indexes.push_back(parse_chunk_index(r->content));
        break;
      case Opcode::kMetadataIndex:
        ix.metadata_indexes.push_back(parse_metadata_index(r->content));
        break;
      default:
        break;
    }
    pos += r->size;
  }
  return ix;
}

void read_indexed(ByteView file, const IndexedMcap& index, RecordVisitor& visitor, std::uint64_t start_ns,
                  std::uint64_t end_ns, const std::set<std::uint16_t>& channel_ids) {
  struct Entry {
    std::uint64_t t;
    std::size_t chunk;
    std::uint64_t offset;
  };
  std::vector<Entry> entries;
  std::vector<Bytes> chunks;
  std::string why;
  for (const auto& ci : index.chunk_indexes) {
    if (ci.message_end_time_ns < start_ns || ci.message_start_time_ns > end_ns) continue;
    const std::string at = "chunk at " + std::to_string(ci.chunk_start_offset) + ": ";
    if (ci.chunk_start_offset >= file.size()) throw FormatError(at + "offset past the end of the file");
    auto r = raw_record(file, ci.chunk_start_offset, why);
    if (!r || r->op != Opcode::kChunk || r->size != ci.chunk_length) throw FormatError(at + "no Chunk record of the indexed length");
    const ChunkHeader c = parse_chunk(r->content);
    chunks.emplace_back();
    decompress(c.compression, c.records, c.uncompressed_size, chunks.back());
    if (c.uncompressed_crc != 0 && crc32(chunks.back()) != c.uncompressed_crc) throw FormatError(at + "chunk CRC mismatch");
    for (const auto& [channel, off] : ci.message_index_offsets) {
      if (!channel_ids.empty() && channel_ids.count(channel) == 0) continue;
      if (off >= file.size()) throw FormatError(at + "message index offset past the end");
      auto m = raw_record(file, off, why);
      if (!m || m->op != Opcode::kMessageIndex) throw FormatError(at + "no MessageIndex at " + std::to_string(off));
      for (const auto& [t, o] : parse_message_index(m->content).entries) {
        if (t >= start_ns && t <= end_ns) entries.push_back({t, chunks.size() - 1, o});
      }
    }
  }
  std::stable_sort(entries.begin(), entries.end(), [](const Entry& a, const Entry& b) { return a.t < b.t; });
  for (const auto& e : entries) {
    auto r = raw_record(chunks[e.chunk], e.offset, why);
    if (!r || r->op != Opcode::kMessage) throw FormatError("message index entry does not point at a Message");
    visitor.on_message(parse_message(r->content));
  }
}

}  // namespace sintonia::recorder::mcap
