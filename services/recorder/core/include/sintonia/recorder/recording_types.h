// The recorder's own types: the gain commits it derives from GainState, and the rows a recording
// yields back. The streams it records are the wire's structs.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "sintonia/wire/types.h"

namespace sintonia::recorder {

// The streams arrive as the wire's structs (wire::SampleBatch, wire::ExperimentEvent); a
// recording stores the phase as sintonia.recording.ExperimentEvent.Phase (STARTED = 1, ...).
int recorded_phase(wire::ExperimentPhase p);
wire::ExperimentPhase phase_of_record(int recorded);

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

const char* phase_name(wire::ExperimentPhase p);
const char* gap_kind_name(GapKind k);

}  // namespace sintonia::recorder
