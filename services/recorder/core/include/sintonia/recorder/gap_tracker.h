// Drop accounting for one sample stream, from the sequence numbers of the batches that arrive.
//
// The tracker keeps next_expected (one past the highest seq seen) and the set of open gaps
// (ranges skipped and not yet filled). For a batch [a, b = a + n):
//   - the part at or above next_expected is accepted; if a > next_expected, [next_expected, a)
//     becomes a GAP;
//   - the part below next_expected is LATE where it falls in an open gap (accepted, the gap
//     shrinks) and DUPLICATE elsewhere (rejected: not recorded again);
//   - a batch below the first seq ever seen extends the stream backwards: it is accepted as LATE,
//     and any hole between it and the old first seq becomes a GAP;
//   - a batch wholly below next_expected but with a first stamp newer than that of the newest
//     batch is a publisher RESTART (seq reset): a new run of seqs starts at it and it is accepted.
//     Old gaps stay missing; expected() keeps counting across runs.
// Stamps tell a restart (time moved on) from a duplicate or a late batch (old stamps).
// Net missing = sum(GAP) - sum(LATE). At most kMaxOpenGaps gaps stay open; when more open, the
// oldest is closed for good (a sample arriving for it later counts as DUPLICATE).
#pragma once

#include <cstdint>
#include <map>
#include <vector>

#include "sintonia/recorder/recording_types.h"

namespace sintonia::recorder {

class GapTracker {
 public:
  static constexpr std::size_t kMaxOpenGaps = 4096;

  /// Accounts samples [first_seq, first_seq + count). Appends what it finds to `anomalies` and the
  /// ranges to record to `accepted` (both cleared first). count == 0 is a no-op.
  void observe(std::uint64_t first_seq, std::uint64_t count, std::int64_t first_stamp_ns,
               std::vector<SeqAnomaly>& anomalies, std::vector<SeqRange>& accepted);

  /// Continues a stream an earlier process recorded up to seq next_expected_seq - 1, the newest
  /// of its samples stamped newest_stamp_ns: the next batch is accounted against that, so a hole
  /// left by a restart of the recorder is a GAP (a batch at s > next_expected_seq opens the gap
  /// [next_expected_seq, s)). Seqs below next_expected_seq are in the earlier files: in the resumed
  /// run they count as DUPLICATE (never recorded twice); a batch below with newer stamps is a
  /// publisher RESTART as usual. Counts (expected, received, ...) start at 0 from this point.
  /// Precondition: !started() (std::logic_error otherwise).
  void resume(std::uint64_t next_expected_seq, std::int64_t newest_stamp_ns);

  bool started() const { return started_; }
  /// First seq of the current run (since the last restart).
  std::uint64_t first_seq() const { return first_seq_; }
  std::uint64_t next_expected() const { return next_expected_; }
  /// Samples the stream should hold: next_expected - first_seq, summed over runs.
  std::uint64_t expected() const { return started_ ? expected_before_ + next_expected_ - first_seq_ : 0; }
  std::uint64_t restarts() const { return restarts_; }
  std::uint64_t received() const { return received_; }     // accepted samples
  std::uint64_t missing() const { return missing_; }       // currently missing (net)
  std::uint64_t duplicates() const { return duplicates_; }
  std::uint64_t late() const { return late_; }
  std::uint64_t gap_events() const { return gap_events_; }
  /// Open gaps, ordered.
  std::vector<SeqRange> open_gaps() const;

 private:
  void open_gap(std::uint64_t a, std::uint64_t b, std::vector<SeqAnomaly>& anomalies);

  bool started_ = false;
  std::uint64_t first_seq_ = 0;
  std::uint64_t next_expected_ = 0;
  std::uint64_t received_ = 0;
  std::uint64_t missing_ = 0;
  std::uint64_t duplicates_ = 0;
  std::uint64_t late_ = 0;
  std::uint64_t gap_events_ = 0;
  std::uint64_t restarts_ = 0;
  std::uint64_t expected_before_ = 0;   // expected samples of the runs before the current one
  std::int64_t newest_stamp_ns_ = 0;    // first stamp of the batch that last advanced next_expected
  bool resumed_run_ = false;            // the current run continues an earlier process's: no extending backwards
  std::map<std::uint64_t, std::uint64_t> gaps_;  // first -> end (exclusive)
};

}  // namespace sintonia::recorder
