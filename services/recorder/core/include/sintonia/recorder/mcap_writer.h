// An MCAP writer (specification at mcap.dev/spec), chunked and indexed, crash-safe by chunk.
//
// What it writes, in order:
//   Magic, Header(profile)                                  at construction
//   Schema / Channel records, in the data section            when registered (before any use)
//   Chunk(records, uncompressed_crc, compression) + one MessageIndex per channel in the chunk
//                                                            each time a chunk closes
//   Metadata records                                         at close()
//   DataEnd(data_section_crc = CRC of every byte before it, leading magic included)
//   Summary: Schema*, Channel*, Statistics, MetadataIndex*, ChunkIndex*
//   SummaryOffset per group, Footer(summary_crc), Magic
//
// Crash safety: a chunk is assembled in memory and handed to the sink whole, followed by its
// message indexes and a sink.sync() (fdatasync) when `sync_each_chunk`. A kill at any moment
// therefore loses at most the open (in-memory) chunk plus a chunk torn while being written;
// everything before it is durable and is found by a linear scan (see mcap_reader.h, recover.h).
//
// Chunk limits (documented defaults, see WriterOptions): a chunk closes when its uncompressed
// records reach chunk_size_bytes (256 KiB) or when its messages span chunk_duration_ns (1 s of
// log time), or when flush_chunk() is called (the recorder calls it on a wall-clock tick too).
//
// Errors: invalid options throw std::invalid_argument at construction. I/O failures never throw:
// the writer turns failed, returns the failing IoStatus from then on and ignores further input.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "sintonia/recorder/byte_sink.h"
#include "sintonia/recorder/compression.h"
#include "sintonia/recorder/mcap_format.h"

namespace sintonia::recorder::mcap {

struct WriterOptions {
  Compression compression = Compression::kZstd;
  int zstd_level = 1;  // [1, 19]; 1 compresses loop samples as well as 3 (ratio 0.672 both) at 1.5x the speed
  std::uint64_t chunk_size_bytes = 256 * 1024;        // uncompressed; [1 KiB, 64 MiB]
  std::uint64_t chunk_duration_ns = 1'000'000'000;    // log-time span; 0 disables
  bool sync_each_chunk = true;                        // sink.sync() after every chunk
  std::string profile = "protobuf";
  std::string library = "sintonia-recorder 0.1";

  /// Throws std::invalid_argument naming the field and its range.
  void validate() const;
};

class McapWriter {
 public:
  /// Writes the magic and Header to `sink` (not owned; must outlive the writer).
  McapWriter(ByteSink& sink, WriterOptions options);
  ~McapWriter() = default;
  McapWriter(const McapWriter&) = delete;
  McapWriter& operator=(const McapWriter&) = delete;

  /// Registers a schema; returns its id (1, 2, ...). `id` > 0 forces an id (recover keeps ids);
  /// throws std::invalid_argument if it is taken.
  std::uint16_t add_schema(const std::string& name, const std::string& encoding, const Bytes& data,
                           std::uint16_t id = 0);
  /// Registers a channel on a registered schema; returns its id (0, 1, ...); `id` >= 0 forces one.
  std::uint16_t add_channel(const std::string& topic, std::uint16_t schema_id,
                            const std::string& message_encoding,
                            const std::map<std::string, std::string>& metadata, int id = -1);

  /// Appends a message to the open chunk; closes the chunk when a limit is reached.
  /// Precondition: channel_id registered (throws std::invalid_argument otherwise).
  IoStatus write_message(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time_ns,
                         std::uint64_t publish_time_ns, ByteView data);

  /// Adds a Metadata record, written at close() (its index goes in the summary).
  void add_metadata(const std::string& name, const std::map<std::string, std::string>& values);
  /// Writes a Metadata record now, in the data section (survives a later crash).
  IoStatus write_metadata_now(const std::string& name,
                              const std::map<std::string, std::string>& values);

  /// Closes the open chunk (if it holds messages): writes it, its message indexes, syncs.
  IoStatus flush_chunk();
  /// Flushes, writes metadata, DataEnd, the summary and the footer, syncs and closes the sink.
  /// Idempotent. After a failure it still closes the sink and returns the first error.
  IoStatus close();

  bool failed() const { return !status_.ok; }
  const IoStatus& status() const { return status_; }
  bool closed() const { return closed_; }
  /// Bytes handed to the sink so far (the file size when all writes succeeded).
  std::uint64_t bytes_written() const { return offset_; }
  /// Uncompressed bytes of the open chunk.
  std::uint64_t open_chunk_bytes() const { return chunk_.size(); }
  std::uint64_t open_chunk_messages() const { return chunk_messages_; }
  /// Messages of one channel in the open chunk (lost if the writer fails now).
  std::uint64_t open_chunk_messages(std::uint16_t channel_id) const {
    auto it = chunk_index_entries_.find(channel_id);
    return it == chunk_index_entries_.end() ? 0 : it->second.entries.size();
  }
  std::uint64_t message_count() const { return stats_.message_count; }
  std::uint32_t chunk_count() const { return stats_.chunk_count; }
  const WriterOptions& options() const { return options_; }

 private:
  IoStatus emit(const Bytes& bytes, bool in_data_section);

  ByteSink& sink_;
  WriterOptions options_;
  Compressor compressor_;
  IoStatus status_;
  bool closed_ = false;
  std::uint64_t offset_ = 0;
  std::uint32_t data_crc_ = 0;

  std::map<std::uint16_t, Schema> schemas_;
  std::map<std::uint16_t, Channel> channels_;
  std::vector<Metadata> pending_metadata_;
  std::vector<MetadataIndex> metadata_indexes_;
  std::vector<ChunkIndex> chunk_indexes_;
  Statistics stats_;

  // Open chunk.
  Bytes chunk_;
  std::uint64_t chunk_messages_ = 0;
  std::uint64_t chunk_start_ns_ = 0;
  std::uint64_t chunk_end_ns_ = 0;
  std::map<std::uint16_t, MessageIndex> chunk_index_entries_;
  // Scratch buffers reused across chunks.
  Bytes compressed_;
  Bytes out_;
};

}  // namespace sintonia::recorder::mcap
