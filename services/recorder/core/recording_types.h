// The recorder's plain input and output types: the streams as they arrive from the loops (the
// daemon converts the transport's structs into these) and the rows a recording yields back.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace sintonia::recorder {

/// A batch of consecutive samples of one loop. Sample i (0-based) has seq first_seq + i, step
/// first_step + i and stamp first_stamp_ns + round(i * ts_s * 1e9).
/// Preconditions (checked by Recorder::ingest): asset_id and loop_id match [A-Za-z0-9_.-]{1,64};
/// ts_s finite and > 0; first_stamp_ns >= 0; reference, measurement and control of equal length
/// n >= 1; schedule of length n or empty (empty: no scheduling signal, recorded as 0).
struct SampleBatch {
  std::string asset_id;
  std::string loop_id;
  std::uint64_t first_seq = 0;
  std::int64_t first_step = 0;
  std::int64_t first_stamp_ns = 0;
  double ts_s = 0.0;
  std::uint64_t gain_version = 0;
  std::string experiment_id;  // empty outside experiments
  std::vector<double> reference;
  std::vector<double> measurement;  // plant output y
  std::vector<double> control;      // plant input u
  std::vector<double> schedule;     // scheduling signal theta
  bool switched_off = false;        // the level was switched off (flight mode) for the whole batch
};

enum class ExperimentPhase { kStarted = 1, kFinished = 2, kAborted = 3 };

struct ExperimentEvent {
  std::string asset_id;
  std::string loop_id;
  std::string experiment_id;
  ExperimentPhase phase = ExperimentPhase::kStarted;
  std::int64_t step = 0;
  std::int64_t stamp_ns = 0;
  std::string reason;
};

struct GainCommitEvent {
  std::string asset_id;
  std::string loop_id;
  std::uint64_t version = 0;
  std::string hash;
  std::vector<double> values;
  std::int64_t commit_step = 0;
  std::int64_t stamp_ns = 0;
};

/// One recorded sample (a row of a dataset or a CSV export).
struct SampleRow {
  std::uint64_t seq = 0;
  std::int64_t step = 0;
  std::int64_t stamp_ns = 0;
  double ts_s = 0.0;
  std::uint64_t gain_version = 0;
  std::string experiment_id;
  double reference = 0.0;
  double measurement = 0.0;
  double control = 0.0;
  double schedule = 0.0;
  bool switched_off = false;
  bool operator==(const SampleRow&) const = default;
};

/// Kinds of sequence anomalies (mirrors sintonia.recording.StreamGap.Kind).
enum class GapKind { kGap = 1, kLate = 2, kDuplicate = 3, kRestart = 4 };

/// A run of sequence numbers [first_seq, first_seq + count).
struct SeqRange {
  std::uint64_t first_seq = 0;
  std::uint64_t count = 0;
  bool operator==(const SeqRange&) const = default;
};

struct SeqAnomaly {
  GapKind kind = GapKind::kGap;
  SeqRange range;
  std::uint64_t next_expected_seq = 0;
  bool operator==(const SeqAnomaly&) const = default;
};

/// Topic names of one loop's streams.
std::string samples_topic(const std::string& asset_id, const std::string& loop_id);
std::string experiment_topic(const std::string& asset_id, const std::string& loop_id);
std::string gain_commit_topic(const std::string& asset_id, const std::string& loop_id);
inline constexpr const char* kGapsTopic = "/sintonia/gaps";

const char* phase_name(ExperimentPhase p);
const char* gap_kind_name(GapKind k);

}  // namespace sintonia::recorder
