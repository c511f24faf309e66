// Dataset selection: one loop's samples between the markers of an experiment or over a time
// range, with the gain sets in force and the loss figures.
#pragma once

#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "sintonia/recorder/loop_recording.h"
#include "sintonia/recorder/recording_types.h"

namespace sintonia::recorder {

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

}  // namespace sintonia::recorder
