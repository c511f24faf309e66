#pragma once
// Restart recovery from the job journal (pure): given the records found at restart, in file
// order, returns for every job whose last record is not final the actions that leave its loops in
// a defined state, and its final state.
#include <string>
#include <vector>

#include "sintonia/tuner/job_types.h"

namespace sintonia::tuner {

struct Recovery {
  std::string job_id;
  wire::JobPhase interrupted_phase = wire::JobPhase::PHASE_QUEUED;
  /// In order: StopExperiment (the experiment in flight, if any); per loop GainRequest DISCARD
  /// (a stage/commit was in flight) and GainRequest ROLLBACK to the pre-job version (a commit was
  /// made, or may have been: the job did not finish, so no commit of it is confirmed);
  /// WriteJournal (the final record); PublishResult (PHASE_FAILED with the reason).
  /// ROLLBACK's expected_version is the committed version when the commit was confirmed. With a
  /// stage/commit in flight it is only the pre-job version as a hint: the commit may or may not have
  /// happened, so the shell must take the expected version from the loop's GainState at restart
  /// (rolling back to the active version just re-applies the same values as a new version).
  std::vector<Action> actions;
  wire::JobPhase final_phase = wire::JobPhase::PHASE_FAILED;
  std::string reason;  // "tuner restarted during <phase>"
};

/// Records of several jobs may interleave; only each job's last record matters. next_seq is the
/// seq given to the final records written (then +1 each); it should be above every seq seen.
std::vector<Recovery> replay_journal(const std::vector<JournalRecord>& records, std::uint64_t next_seq);

}  // namespace sintonia::tuner
