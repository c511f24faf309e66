// Per-file inspection of a recording (`sintonia record info`): its state, channels, the gaps its
// /sintonia/gaps channel records, and the loss of each sample stream. Pure: the file is passed in
// as bytes. (Its text and JSON renderings are the CLI's: sintonia/recorder/render.h.)
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "sintonia/recorder/mcap_reader.h"
#include "sintonia/recorder/recording_types.h"

namespace sintonia::recorder {

struct ChannelInfo {
  std::uint16_t id = 0;
  std::string topic;
  std::string schema_name;
  std::string schema_encoding;
  std::string message_encoding;
  std::map<std::string, std::string> metadata;
  std::uint64_t message_count = 0;
  std::uint64_t first_log_time_ns = 0;
  std::uint64_t last_log_time_ns = 0;
};

/// A StreamGap message found in a file.
struct GapRecord {
  std::string asset_id;
  std::string loop_id;
  std::string topic;
  SeqAnomaly anomaly;
  std::int64_t detected_stamp_ns = 0;
};

/// Loss of one sample stream as recorded in a file's /sintonia/gaps channel.
struct StreamLossInfo {
  std::string topic;
  std::uint64_t samples = 0;  // messages on the topic in this file
  std::uint64_t gap_events = 0;
  std::uint64_t gap_samples = 0;
  std::uint64_t late_samples = 0;
  std::uint64_t duplicate_samples = 0;
  std::uint64_t restarts = 0;  // publisher restarts (seq reset)
  /// gap_samples - late_samples, floored at 0 (a late fill may land in a later file).
  std::uint64_t net_missing() const { return gap_samples > late_samples ? gap_samples - late_samples : 0; }
};

struct FileInfo {
  mcap::ScanReport scan;
  std::string index_problem;  // verify_indexes() for complete files; "" = indexes consistent
  std::vector<ChannelInfo> channels;
  std::vector<GapRecord> gaps;
  std::vector<StreamLossInfo> streams;  // one per samples topic
  std::vector<mcap::Metadata> metadata;
  std::uint64_t message_count = 0;
  std::uint64_t first_log_time_ns = 0;
  std::uint64_t last_log_time_ns = 0;
  bool has_gaps() const;
};

/// Inspects one file (closed or not). Throws mcap::FormatError if it is not MCAP at all.
FileInfo inspect_file(mcap::ByteView file);

}  // namespace sintonia::recorder
