// Reading recordings back: per-file inspection (`sintonia record info`), the samples and events of
// a loop, datasets between two markers with their loss figures, CSV export and dataset files.
// Pure: files are passed in as bytes (whole files; the io target reads them).
#pragma once

#include <cstdint>
#include <map>
#include <ostream>
#include <stdexcept>
#include <string>
#include <vector>

#include "sintonia/recorder/byte_sink.h"
#include "sintonia/recorder/mcap_reader.h"
#include "sintonia/recorder/mcap_writer.h"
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
/// Human-readable and JSON renderings for `sintonia-record info`.
std::string info_text(const std::string& path, const FileInfo& info);
std::string info_json(const std::string& path, const FileInfo& info);

/// Everything recorded for one loop, decoded, in file order.
struct LoopRecording {
  std::string asset_id;
  std::string loop_id;
  std::vector<SampleRow> samples;
  std::vector<wire::ExperimentEvent> experiments;
  std::vector<GainCommitEvent> gain_commits;
};

/// Decodes the loops found in `files`. Key "asset/loop". Closed files are read through their
/// indexes (messages in log-time order), files never closed by a linear scan (file order; a torn
/// tail is skipped).
/// Throws mcap::FormatError if a file is not MCAP, or if a message does not parse with its schema.
std::map<std::string, LoopRecording> load_loops(const std::vector<mcap::ByteView>& files);

/// What the tuner asks for: one loop, between the STARTED and FINISHED/ABORTED markers of an
/// experiment (experiment_id set), or over [from_ns, to_ns] (experiment_id empty).
struct DatasetRequest {
  std::string asset_id;
  std::string loop_id;
  std::string experiment_id;
  std::int64_t from_ns = 0;
  std::int64_t to_ns = 0;
};

/// Loss figures of a dataset. expected = received + missing. Gaps are runs of missing seqs
/// between consecutive samples in time order (a seq going back, a publisher restart, is no gap);
/// at the edges they are inferred from the markers' steps (experiment) or from the neighbouring
/// samples just outside the range (time range), so a loss at an edge is never hidden.
struct LossFigures {
  std::uint64_t expected = 0;
  std::uint64_t received = 0;  // distinct samples in the dataset
  std::uint64_t missing = 0;
  std::uint64_t duplicates = 0;  // repeated seqs found in the files (kept once)
  std::vector<SeqRange> gaps;
  bool complete() const { return missing == 0; }
};

struct Dataset {
  DatasetRequest request;
  std::vector<SampleRow> samples;             // ordered by stamp (then seq), each sample once
  std::vector<wire::ExperimentEvent> markers;       // the experiment's STARTED and end markers
  std::vector<GainCommitEvent> gain_commits;  // the one in force at the start, and those inside
  std::string outcome;                        // "FINISHED", "ABORTED", or "" for a time range
  std::int64_t start_step = 0;                // experiment: marker steps, inclusive
  std::int64_t end_step = 0;
  std::int64_t start_ns = 0;                  // first and last sample stamps (or markers)
  std::int64_t end_ns = 0;
  LossFigures loss;
};

/// Bad dataset requests: unknown loop, unknown experiment, no end marker, empty range.
class DatasetError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Experiment: samples with start.step <= step <= end.step, where start is the STARTED marker and
/// end the first FINISHED/ABORTED marker after it. Time range: samples with from_ns <= stamp_ns <=
/// to_ns. Throws DatasetError (the message names the loop/experiment and lists what exists).
Dataset extract_dataset(const std::map<std::string, LoopRecording>& loops, const DatasetRequest& req);

/// CSV with a header row: asset_id,loop_id,seq,step,stamp_ns,ts_s,gain_version,experiment_id,
/// reference,measurement,control,schedule,switched_off (0/1). Doubles printed with 17 significant
/// digits (exact).
void write_samples_csv(const std::string& asset_id, const std::string& loop_id,
                       const std::vector<SampleRow>& rows, std::ostream& out);

/// The recorder's answer to a dataset request (see README.md, "Datasets on demand").
struct DatasetReply {
  bool ok = false;
  std::string error;       // why not (unknown loop or experiment, no end marker, I/O), when !ok
  std::string outcome;     // FINISHED / ABORTED / "" (time range)
  std::int64_t start_ns = 0;
  std::int64_t end_ns = 0;
  LossFigures loss;        // the tuner refuses the dataset when !loss.complete()
};

/// Extracts the dataset of `req` from a loop's recording files (closed or still being written)
/// and writes it as an MCAP file to `out` (write_dataset_mcap). Never throws for bad requests or
/// bad files: the reply says why.
DatasetReply answer_dataset_request(const std::vector<mcap::ByteView>& files, const DatasetRequest& req,
                                    ByteSink& out);

/// Writes a dataset as a small MCAP file of the loop's four channels, plus a Metadata record
/// "sintonia.dataset" with the request and the loss figures (expected, received, missing,
/// duplicates, gaps as "first:count,...").
IoStatus write_dataset_mcap(const Dataset& d, ByteSink& sink, mcap::WriterOptions options = {});

}  // namespace sintonia::recorder
