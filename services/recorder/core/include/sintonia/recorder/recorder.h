// The recorder's core: per-loop crash-safe MCAP files with drop accounting, rotation and clean
// shutdown. No clocks, no threads, no DDS: the daemon passes the time in (now_ns, wall clock ns
// since the Unix epoch) and calls ingest() from one thread.
//
// Files: <output_dir>/<asset_id>/<loop_id>/<start_ns>_<index 4 digits>.mcap, one loop per file
// (four channels, see loop_file.h). A loop's file rotates when it reaches rotate_bytes or is
// older than rotate_period_ns; the gap tracker carries over, so rotation never looks like a gap.
//
// Failure isolation: each loop has its own file. An I/O failure (unwritable directory, disk full)
// stops only that loop: ingest() returns kFailed with the error, the samples it could not write
// are counted as lost_io, and tick() retries a new file every retry_period_ns. Samples dropped
// while failed are not fed to the gap tracker, so once a file opens again the hole shows up as a
// GAP inside the new file. Other loops keep recording.
//
// Restarts: when a loop first appears, the recorder reads the newest of the loop's files that
// earlier processes left in its directory (closed, or torn by a kill -9: that one is first
// recovered in place, see recover.h) and resumes the loop's gap tracker after that file's newest
// sample. The hole a restart leaves is therefore a GAP in the new file, in `sintonia record info`
// and in every dataset that spans it. A file there that does not parse is quarantined
// (loop_directory.h) and the one before it is used. What it did is in take_warnings().
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "sintonia/recorder/byte_sink.h"
#include "sintonia/recorder/gap_tracker.h"
#include "sintonia/recorder/loop_file.h"
#include "sintonia/recorder/mcap_writer.h"
#include "sintonia/recorder/recording_types.h"

namespace sintonia::recorder {

/// The file system as the recorder needs it (POSIX in the io target, in memory in tests).
class FileSystem {
 public:
  virtual ~FileSystem() = default;
  /// mkdir -p.
  virtual IoStatus make_directories(const std::string& path) = 0;
  /// Creates a new file (fails if it exists). nullptr and `status` set on failure.
  virtual std::unique_ptr<ByteSink> create(const std::string& path, IoStatus& status) = 0;
  /// Removes a file (one that holds no data: its writes failed).
  virtual IoStatus remove(const std::string& path) = 0;
  /// rename(2): `to` is replaced if it exists.
  virtual IoStatus rename(const std::string& from, const std::string& to) = 0;
  /// The names (not paths) of the regular files in `dir`, in no order. A missing `dir` has none.
  virtual IoStatus list(const std::string& dir, std::vector<std::string>& names) = 0;
  /// Reads a whole file into `out`.
  virtual IoStatus read(const std::string& path, mcap::Bytes& out) = 0;
};

struct RecorderConfig {
  std::string output_dir;
  /// Loops to record as "asset_id/loop_id"; empty records every loop that appears.
  std::vector<std::string> loops;
  mcap::WriterOptions writer;
  std::uint64_t rotate_bytes = 512ULL * 1024 * 1024;        // 0: no size rotation; else >= 64 KiB
  std::int64_t rotate_period_ns = 3600LL * 1'000'000'000;   // 0: no time rotation
  /// tick() closes a chunk that has been open this long (wall time): bounds what a crash loses
  /// for slow loops, whose chunks fill slowly.
  std::int64_t chunk_flush_period_ns = 1'000'000'000;       // > 0
  std::int64_t retry_period_ns = 5'000'000'000;             // > 0

  /// Throws std::invalid_argument naming the field and the allowed range.
  void validate() const;
};

enum class IngestResult {
  kRecorded,  // written (or, for duplicates, accounted)
  kIgnored,   // loop not selected for recording
  kRejected,  // invalid input; nothing recorded
  kFailed,    // the loop's file failed (I/O); samples counted as lost_io
};

struct IngestStatus {
  IngestResult result = IngestResult::kRecorded;
  std::string error;  // why, for kRejected and kFailed
};

struct LoopStatus {
  std::string loop;  // "asset_id/loop_id"
  std::string current_file;
  std::vector<std::string> files;
  std::uint64_t samples_recorded = 0;  // accepted and handed to a writer
  /// Of those, the ones still in the open chunk (in memory): what a crash now would lose.
  /// samples_recorded - samples_in_open_chunk are on disk (synced when sync_each_chunk).
  std::uint64_t samples_in_open_chunk = 0;
  std::uint64_t samples_expected = 0;  // from the sequence numbers
  std::uint64_t samples_missing = 0;   // net gaps
  std::uint64_t duplicates = 0;
  std::uint64_t late = 0;
  std::uint64_t gap_events = 0;
  std::uint64_t samples_lost_io = 0;   // received but not written because of an I/O failure
  std::uint64_t events_recorded = 0;   // experiment markers and gain commits
  /// The earlier file the accounting resumed from, and its next expected seq ("" and 0: none).
  std::string resumed_from;
  std::uint64_t resumed_next_seq = 0;
  bool failed = false;
  std::string error;
};

class Recorder {
 public:
  /// Validates the config (throws std::invalid_argument). `fs` must outlive the recorder.
  Recorder(RecorderConfig config, FileSystem& fs);
  ~Recorder();
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  /// Sample i (0-based) of a batch has seq first_seq + i, step first_step + i and stamp
  /// first_stamp_ns + round(i * ts_s * 1e9). Rejected with the field named unless asset_id and
  /// loop_id match [A-Za-z0-9_.-]{1,64}, ts_s is finite and > 0, first_stamp_ns >= 0, and
  /// reference, measurement and control have one length n >= 1 and schedule n or 0 (recorded as 0).
  IngestStatus ingest(const wire::SampleBatch& batch, std::int64_t now_ns);
  IngestStatus ingest(const wire::ExperimentEvent& event, std::int64_t now_ns);
  IngestStatus ingest(const GainCommitEvent& event, std::int64_t now_ns);

  /// Periodic housekeeping: flushes chunks open longer than chunk_flush_period_ns, rotates files
  /// older than rotate_period_ns, retries failed loops.
  void tick(std::int64_t now_ns);
  /// Closes every file cleanly (summary, indexes, footer): the SIGTERM path. Idempotent.
  void close();
  /// Closes the open chunk of one loop now, so that its files on disk hold every sample received
  /// (before answering a dataset request). Unknown or failed loop: a failing IoStatus saying so.
  IoStatus flush(const std::string& asset_id, const std::string& loop_id);

  std::vector<LoopStatus> status() const;
  /// Lines for the log since the last call: files quarantined or recovered when a loop resumed,
  /// e.g. "quad/roll: quarantined /rec/quad/roll/1_0000.mcap as ....quarantined: not an MCAP
  /// file: missing leading magic".
  std::vector<std::string> take_warnings();
  /// Selected loops (config.loops) that never sent anything: an "unknown loop" in the config.
  std::vector<std::string> selected_but_unseen() const;

 private:
  struct Loop;
  Loop* loop_for(const std::string& asset_id, const std::string& loop_id, std::int64_t now_ns,
                 IngestStatus& st);
  std::string loop_dir(const Loop& l) const;
  void resume(Loop& l);
  void recover_in_place(const Loop& l, const std::string& path, const mcap::Bytes& bytes);
  bool open_file(Loop& l, std::int64_t now_ns);
  void close_file(Loop& l);
  void fail(Loop& l, std::string error, std::int64_t now_ns);  // by value: callers pass the writer's own error
  void after_write(Loop& l, std::int64_t now_ns);

  RecorderConfig config_;
  FileSystem& fs_;
  std::set<std::string> selected_;
  std::map<std::string, std::unique_ptr<Loop>> loops_;
  bool closed_ = false;
  std::vector<std::string> warnings_;
  // Scratch reused across batches.
  std::vector<SeqAnomaly> anomalies_;
  std::vector<SeqRange> accepted_;
};

/// Checks an asset or loop id: [A-Za-z0-9_.-]{1,64}, not "." or "..". Returns "" or the error.
std::string check_id(const std::string& field, const std::string& value);

}  // namespace sintonia::recorder
