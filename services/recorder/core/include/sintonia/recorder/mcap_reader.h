// An MCAP reader over a whole file held in memory, two ways:
//   scan_mcap     linear, from the leading magic: reads closed files and files never closed (a
//                 crashed writer) alike, stopping at the first torn or corrupt record and
//                 reporting where the intact data ends;
//   open_indexed  from the end: Footer -> summary (schemas, channels, statistics, chunk indexes),
//   read_indexed  then only the chunks and messages a time range / channel set needs, through
//                 the ChunkIndex and MessageIndex records.
//
// Every chunk is checked against its uncompressed_crc before any of its messages is delivered;
// the data section CRC (DataEnd) and the summary CRC (Footer) are checked when present.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "sintonia/recorder/mcap_format.h"

namespace sintonia::recorder::mcap {

/// Receives records in file order. Views are valid only during the call.
class RecordVisitor {
 public:
  virtual ~RecordVisitor() = default;
  virtual void on_schema(const Schema& /*schema*/) {}
  virtual void on_channel(const Channel& /*channel*/) {}
  virtual void on_message(const MessageView& /*message*/) {}
  virtual void on_metadata(const Metadata& /*metadata*/) {}
};

struct ScanReport {
  Header header;
  /// DataEnd, summary, Footer and trailing magic all present and their CRCs valid.
  bool complete = false;
  /// Offset just past the last intact data-section record: what a recovery keeps.
  std::uint64_t valid_end = 0;
  std::uint64_t file_size = 0;
  /// Why the scan stopped before a complete file ("" when complete).
  std::string problem;
  std::uint64_t chunk_count = 0;
  std::uint64_t message_count = 0;
  std::uint64_t metadata_count = 0;
  std::set<std::string> compressions;  // of the chunks seen ("" = none)
  bool data_crc_present = false;       // DataEnd carried a non-zero CRC
  bool data_crc_ok = false;
  bool summary_crc_ok = false;
  std::optional<Statistics> statistics;      // from the summary
  std::vector<ChunkIndex> chunk_indexes;     // from the summary
  std::vector<MetadataIndex> metadata_indexes;
  std::uint64_t summary_schema_count = 0;
  std::uint64_t summary_channel_count = 0;
};

/// Scans `file`. Throws FormatError only when it is not an MCAP file at all (no leading magic or
/// no Header record); anything after the Header that is torn or corrupt ends the scan with
/// report.problem set.
ScanReport scan_mcap(ByteView file, RecordVisitor& visitor);

/// Checks, for a complete file, that the summary's chunk and message indexes point at the records
/// the scan found: each ChunkIndex at a Chunk record of the stated length, each MessageIndex
/// offset at a MessageIndex record of the stated channel, and each index entry at a Message of
/// that channel and log time inside the decompressed chunk. Returns "" if all hold, else the first
/// discrepancy.
std::string verify_indexes(ByteView file, const ScanReport& report);

/// The summary of a closed file, found from its end: Footer -> summary section.
struct IndexedMcap {
  Header header;
  Footer footer;
  std::map<std::uint16_t, Schema> schemas;
  std::map<std::uint16_t, Channel> channels;
  std::optional<Statistics> statistics;
  std::vector<ChunkIndex> chunk_indexes;
  std::vector<MetadataIndex> metadata_indexes;
};

/// Opens a closed file through its footer and summary (no scan of the data section). Checks
/// both magics and the summary CRC. Throws FormatError if the file is not MCAP, is not closed
/// (no footer: use scan_mcap / recover_mcap) or has no summary.
IndexedMcap open_indexed(ByteView file);

/// Delivers, in log-time order, the messages with log time in [start_ns, end_ns] of the channels
/// in `channel_ids` (empty: all), reading only the chunks whose ChunkIndex overlaps the range and,
/// inside them, only the records their MessageIndex points at. Each chunk read is checked against
/// its CRC. Throws FormatError on an index that does not point at what it claims.
void read_indexed(ByteView file, const IndexedMcap& index, RecordVisitor& visitor,
                  std::uint64_t start_ns = 0, std::uint64_t end_ns = UINT64_MAX,
                  const std::set<std::uint16_t>& channel_ids = {});

}  // namespace sintonia::recorder::mcap
