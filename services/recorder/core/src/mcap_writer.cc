#include "sintonia/recorder/mcap_writer.h"

#include <algorithm>
#include <stdexcept>

namespace sintonia::recorder::mcap {

void WriterOptions::validate() const {
  if (chunk_size_bytes < 1024 || chunk_size_bytes > 64ULL * 1024 * 1024) {
    throw std::invalid_argument("chunk_size_bytes must be in [1024, 67108864] (got " +
                                std::to_string(chunk_size_bytes) + ")");
  }
  if (compression == Compression::kZstd && (zstd_level < 1 || zstd_level > 19)) {
    throw std::invalid_argument("zstd_level must be in [1, 19] (got " +
                                std::to_string(zstd_level) + ")");
  }
}

McapWriter::McapWriter(ByteSink& sink, WriterOptions options)
    : sink_(sink),
      options_((options.validate(), std::move(options))),
      compressor_(options_.compression, options_.zstd_level) {
  chunk_.reserve(options_.chunk_size_bytes + 4096);
  Bytes b;
  RecordEncoder e(b);
  e.magic();
  e.header(Header{options_.profile, options_.library});
  emit(b, true);
}

IoStatus McapWriter::emit(const Bytes& bytes, bool in_data_section) {
  if (!status_.ok) return status_;
  if (in_data_section) data_crc_ = crc32(bytes, data_crc_);
  status_ = sink_.write(bytes);
  if (status_.ok) offset_ += bytes.size();
  return status_;
}

std::uint16_t McapWriter::add_schema(const std::string& name, const std::string& encoding,
                                     const Bytes& data, std::uint16_t id) {
  if (id == 0) id = schemas_.empty() ? 1 : static_cast<std::uint16_t>(schemas_.rbegin()->first + 1);
  if (schemas_.count(id) != 0) {
    throw std::invalid_argument("schema id " + std::to_string(id) + " is already registered");
  }
  Schema s{id, name, encoding, data};
  Bytes b;
  RecordEncoder(b).schema(s);
  emit(b, true);
  schemas_.emplace(id, std::move(s));
  stats_.schema_count = static_cast<std::uint16_t>(schemas_.size());
  return id;
}

std::uint16_t McapWriter::add_channel(const std::string& topic, std::uint16_t schema_id,
                                      const std::string& message_encoding,
                                      const std::map<std::string, std::string>& metadata, int id) {
  if (schema_id != 0 && schemas_.count(schema_id) == 0) {
    throw std::invalid_argument("channel " + topic + ": schema_id " + std::to_string(schema_id) +
                                " is not registered");
  }
  std::uint16_t cid = 0;
  if (id >= 0) {
    if (id > 0xFFFF) throw std::invalid_argument("channel id must be in [0, 65535]");
    cid = static_cast<std::uint16_t>(id);
  } else if (!channels_.empty()) {
    cid = static_cast<std::uint16_t>(channels_.rbegin()->first + 1);
  }
  if (channels_.count(cid) != 0) {
    throw std::invalid_argument("channel id " + std::to_string(cid) + " is already registered");
  }
  Channel c{cid, schema_id, topic, message_encoding, metadata};
  Bytes b;
  RecordEncoder(b).channel(c);
  emit(b, true);
  channels_.emplace(cid, std::move(c));
  stats_.channel_count = static_cast<std::uint32_t>(channels_.size());
  return cid;
}

IoStatus McapWriter::write_message(std::uint16_t channel_id, std::uint32_t sequence,
                                   std::uint64_t log_time_ns, std::uint64_t publish_time_ns,
                                   ByteView data) {
  if (!status_.ok) return status_;
  if (closed_) return IoStatus::Fail("write_message on a closed writer (" + sink_.name() + ")");
  if (channels_.count(channel_id) == 0) {
    throw std::invalid_argument("write_message: channel_id " + std::to_string(channel_id) +
                                " is not registered");
  }
  const std::uint64_t offset = chunk_.size();
  RecordEncoder(chunk_).message(MessageView{channel_id, sequence, log_time_ns, publish_time_ns, data});
  auto& idx = chunk_index_entries_[channel_id];
  idx.channel_id = channel_id;
  idx.entries.emplace_back(log_time_ns, offset);
  if (chunk_messages_ == 0) {
    chunk_start_ns_ = log_time_ns;
    chunk_end_ns_ = log_time_ns;
  } else {
    chunk_start_ns_ = std::min(chunk_start_ns_, log_time_ns);
    chunk_end_ns_ = std::max(chunk_end_ns_, log_time_ns);
  }
  ++chunk_messages_;

  if (stats_.message_count == 0) {
    stats_.message_start_time_ns = log_time_ns;
    stats_.message_end_time_ns = log_time_ns;
  } else {
    stats_.message_start_time_ns = std::min(stats_.message_start_time_ns, log_time_ns);
    stats_.message_end_time_ns = std::max(stats_.message_end_time_ns, log_time_ns);
  }
  ++stats_.message_count;
  ++stats_.channel_message_counts[channel_id];

  const bool full = chunk_.size() >= options_.chunk_size_bytes;
  const bool old = options_.chunk_duration_ns > 0 &&
                   chunk_end_ns_ - chunk_start_ns_ >= options_.chunk_duration_ns;
  if (full || old) return flush_chunk();
  return status_;
}

IoStatus McapWriter::flush_chunk() {
  if (!status_.ok || chunk_messages_ == 0) return status_;
  const std::uint32_t records_crc = crc32(chunk_);
  compressor_.compress(chunk_, compressed_);

  out_.clear();
  RecordEncoder e(out_);
  ChunkIndex ci;
  ci.message_start_time_ns = chunk_start_ns_;
  ci.message_end_time_ns = chunk_end_ns_;
  ci.chunk_start_offset = offset_;
  ci.compression = compression_name(options_.compression);
  ci.compressed_size = compressed_.size();
  ci.uncompressed_size = chunk_.size();
  ci.chunk_length = e.chunk(ChunkHeader{chunk_start_ns_, chunk_end_ns_, chunk_.size(), records_crc,
                                        ci.compression, compressed_});
  const std::size_t records_end = out_.size();
  for (const auto& [id, idx] : chunk_index_entries_) {
    if (idx.entries.empty()) continue;
    ci.message_index_offsets[id] = offset_ + out_.size();
    ci.message_index_length += e.message_index(idx);
  }
  // Data section CRC. Uncompressed records already have their CRC: combine instead of a second
  // pass over them (the costliest step of the write path otherwise).
  const ByteView all(out_);
  const std::size_t records_begin = records_end - compressed_.size();
  std::uint32_t crc = crc32(all.subspan(0, records_begin), data_crc_);
  if (options_.compression == Compression::kNone) {
    crc = crc32_combine(crc, records_crc, compressed_.size());
  } else {
    crc = crc32(all.subspan(records_begin, compressed_.size()), crc);
  }
  crc = crc32(all.subspan(records_end), crc);
  if (!emit(out_, false).ok) return status_;
  data_crc_ = crc;
  if (options_.sync_each_chunk) {
    status_ = sink_.sync();
    if (!status_.ok) return status_;
  }
  chunk_indexes_.push_back(std::move(ci));
  ++stats_.chunk_count;

  chunk_.clear();
  chunk_messages_ = 0;
  for (auto& [id, idx] : chunk_index_entries_) idx.entries.clear();
  return status_;
}

void McapWriter::add_metadata(const std::string& name,
                              const std::map<std::string, std::string>& values) {
  pending_metadata_.push_back(Metadata{name, values});
}

IoStatus McapWriter::write_metadata_now(const std::string& name,
                                        const std::map<std::string, std::string>& values) {
  if (!status_.ok) return status_;
  Bytes b;
  const std::uint64_t at = offset_;
  const auto len = RecordEncoder(b).metadata(Metadata{name, values});
  if (emit(b, true).ok) {
    metadata_indexes_.push_back(MetadataIndex{at, len, name});
    ++stats_.metadata_count;
  }
  return status_;
}

IoStatus McapWriter::close() {
  if (closed_) return status_;
  closed_ = true;
  flush_chunk();
  for (const auto& m : pending_metadata_) write_metadata_now(m.name, m.metadata);
  pending_metadata_.clear();
  if (status_.ok) {
    Bytes b;
    RecordEncoder e(b);
    e.data_end(data_crc_);
    emit(b, false);
  }
  if (status_.ok) {
    // Summary section; its CRC runs from here through the footer's summary_offset_start.
    const std::uint64_t summary_start = offset_;
    Bytes s;
    RecordEncoder e(s);
    std::vector<SummaryOffset> groups;
    auto group = [&](Opcode op, auto&& body) {
      const std::uint64_t start = summary_start + s.size();
      body();
      const std::uint64_t len = summary_start + s.size() - start;
      if (len > 0) groups.push_back(SummaryOffset{op, start, len});
    };
    group(Opcode::kSchema, [&] {
      for (const auto& [id, sc] : schemas_) e.schema(sc);
    });
    group(Opcode::kChannel, [&] {
      for (const auto& [id, c] : channels_) e.channel(c);
    });
    group(Opcode::kStatistics, [&] { e.statistics(stats_); });
    group(Opcode::kMetadataIndex, [&] {
      for (const auto& m : metadata_indexes_) e.metadata_index(m);
    });
    group(Opcode::kChunkIndex, [&] {
      for (const auto& c : chunk_indexes_) e.chunk_index(c);
    });
    const std::uint64_t summary_offset_start = summary_start + s.size();
    for (const auto& g : groups) e.summary_offset(g);
    Footer f{summary_start, summary_offset_start, 0};
    Bytes footer;
    RecordEncoder(footer).footer(f);
    // CRC covers the footer's opcode, length and both offsets, not its CRC field.
    std::uint32_t crc = crc32(s);
    crc = crc32(ByteView(footer.data(), footer.size() - 4), crc);
    f.summary_crc = crc;
    e.footer(f);
    e.magic();
    emit(s, false);
  }
  if (status_.ok) {
    const IoStatus st = sink_.sync();
    if (!st.ok) status_ = st;
  }
  const IoStatus c = sink_.close();
  if (status_.ok && !c.ok) status_ = c;
  return status_;
}

}  // namespace sintonia::recorder::mcap
