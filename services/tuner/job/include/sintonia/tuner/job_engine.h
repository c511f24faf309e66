#pragma once
// The tuner's job engine as a functional core. The shell (services/tuner/daemon) feeds it events
// with the current time in seconds and carries out the actions it returns, in order; the engine
// never does I/O, never reads a clock and never blocks.
//
// One job per loop at a time: a job holds every loop of its request (a cascade holds all its
// levels), and many jobs on disjoint loops run in parallel. A job first takes the controller's
// lease on each of its loops (GAIN_LEASE; lease.h), so that no one else stages, commits or starts
// an experiment there until it ends and gives them back (GAIN_RELEASE). Each job walks its
// recipe's steps:
//   PHASE_EXPERIMENT (start; wait for the ack and the end) -> PHASE_DATA (request the dataset of the
//   tuned loop; data-quality gate; a dataset the recorder cannot give fails the job) -> PHASE_SOLVING (VRFT) -> PHASE_VERIFYING (controller core
//   checks + independent ARX verification) -> by policy:
//     APPLY_LOG_ONLY      never touches gains: the candidate goes into the report;
//     APPLY_ON_APPROVAL   PHASE_AWAITING_APPROVAL until JOB_APPROVE (commit) or JOB_REJECT;
//     APPLY_GUARDED_TRIAL PHASE_COMMITTING (stage, then commit naming the staged set's version and
//                         hash) -> PHASE_GUARDED_TRIAL (an experiment with the new gains, watched
//                         sample by sample; divergence / saturation / output limit -> stop +
//                         rollback, final PHASE_ROLLED_BACK; its dataset passes the experiment's
//                         data gate, less the excitation checks, or the commit is rolled back).
// A commit whose reply never came may have been carried out: the job rolls the loop back (expecting
// the version the commit would have made) and fails; a loop never stays on gains that did not pass
// their trial. A controller restart (a new GainState incarnation) during an experiment fails the
// job at once; a change of a loop's gains by anyone else (an operator's rollback) aborts it.
// Abort (operator, timeouts, a failed step) in any phase stops the experiment in flight, discards
// a staged set and rolls every loop this job committed back to the version active when the job
// started; the job ends once the gain service confirmed every rollback.
// Final phases: PHASE_DONE, PHASE_FAILED (reason), PHASE_ABORTED (operator), PHASE_ROLLED_BACK.
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "sintonia/tuner/guard.h"
#include "sintonia/tuner/job_types.h"
#include "sintonia/tuner/recipe.h"
#include "sintonia/wire/types.h"

namespace sintonia::tuner {

struct EngineOptions {
  std::string responder = "tuner";
  std::string report_root = "reports";     // JobResult.report_path = report_root/job_id
  GuardOptions guard;                       // ts_s is taken from the loop; the rest as given
};

struct RequestOutcome {
  wire::TuningReply reply;                  // STATUS_OK or the rejection with its reason
  std::vector<Action> actions;              // empty on rejection
};
struct ControlOutcome {
  wire::JobControlReply reply;
  std::vector<Action> actions;
};

class JobEngine {
 public:
  /// Throws std::invalid_argument naming "loops" on a duplicate (asset_id, loop_id).
  explicit JobEngine(std::vector<LoopConfig> loops, EngineOptions opt = {});
  ~JobEngine();
  JobEngine(JobEngine&&) noexcept;
  JobEngine& operator=(JobEngine&&) noexcept;

  /// Validates and, if accepted, starts the job. Rejections (no state change at all):
  ///   STATUS_INVALID      empty/duplicate job_id, NaN/Inf in any number, timeouts <= 0, unknown
  ///                       recipe, infeasible reference model, bad filter (message names the field);
  ///   STATUS_NOT_FOUND    a loop not in the table;
  ///   STATUS_BUSY         a loop held by another job (names it);
  ///   STATUS_UNAUTHORIZED requester not in a loop's allowed_requesters (empty list: anyone);
  ///   STATUS_REJECTED     wrong controller class or method for the loop.
  RequestOutcome on_request(const wire::TuningRequest& request, double now_s);
  /// JOB_ABORT in any phase; JOB_APPROVE / JOB_REJECT only in PHASE_AWAITING_APPROVAL
  /// (STATUS_REJECTED otherwise); unknown job: STATUS_NOT_FOUND.
  ControlOutcome on_control(const wire::JobControl& control, double now_s);
  /// The controller's answer to StartExperiment (accepted = STATUS_OK); start_step: the plant step
  /// its first sample has (-1: not known); incarnation: the controller process that runs it.
  std::vector<Action> on_experiment_ack(const std::string& experiment_id, bool accepted, const std::string& reason,
                                        std::int64_t start_step, std::uint64_t incarnation, double now_s);
  /// ExperimentEvent: EXPERIMENT_FINISHED / EXPERIMENT_ABORTED (with the controller's reason).
  std::vector<Action> on_experiment_event(const std::string& experiment_id, wire::ExperimentPhase phase,
                                          const std::string& reason, double now_s);
  std::vector<Action> on_dataset(const Dataset& dataset, double now_s);
  /// The dataset of experiment_id could not be had (the recorder refused it, never replied, or
  /// its file held no samples of loop_id); reason says which. A tuning or validation step ends the
  /// job PHASE_FAILED, a guarded trial PHASE_ROLLED_BACK (a commit is never kept unjudged); either
  /// way through the abort path, with "dataset of <loop_id> (experiment <id>): <reason>".
  /// Ignored unless the job is waiting for that dataset.
  std::vector<Action> on_dataset_error(const std::string& experiment_id, const std::string& loop_id,
                                       const std::string& reason, double now_s);
  /// The gain service's reply for a GainRequest of this loop, or its absence.
  std::vector<Action> on_gain_reply(const GainReplyEvent& reply, double now_s);
  /// Live samples of the guarded trial (the loop's SampleBatch fields; first_step: the plant step
  /// of the batch's first sample). The stream judges the trial only while it is complete from the
  /// trial's first sample on; otherwise the trial is judged on its dataset.
  std::vector<Action> on_trial_samples(const std::string& experiment_id, std::int64_t first_step,
                                       const std::vector<double>& reference, const std::vector<double>& measurement,
                                       const std::vector<double>& control, double now_s);
  /// Time passing: experiment_timeout_s and job_timeout_s.
  std::vector<Action> on_time(double now_s);
  /// The shell mirrors every GainState here (also outside jobs); the gain set's ids are the wire's
  /// (asset, loop). A later incarnation than the one that acknowledged the running experiment (the
  /// controller restarted: the experiment is gone), or a version a job did not make, ends the job
  /// holding the loop.
  std::vector<Action> on_gain_state(const wire::GainState& state, double now_s);
  /// A WriteJournal of job_id could not be carried out (full disk): the job fails (its loops back
  /// on their pre-job gains), since a restart could not recover it.
  std::vector<Action> on_journal_failure(const std::string& job_id, const std::string& reason, double now_s);
  /// At restart, before any request: the journal's records in file order, with the final records
  /// of its recovery (replay_journal), so that every job in them has ended. Each job's last record
  /// becomes its result (final phase and reason), and its id stays taken: a resend of the request
  /// that started it (same request id; its reply was lost with the old process) is answered
  /// STATUS_OK again and starts nothing, any other request with the id is refused. The engine's
  /// journal seq continues after the highest seq in them.
  void restore(const std::vector<JournalRecord>& records);

  /// Introspection for the shell and the tests.
  std::optional<wire::JobPhase> phase(const std::string& job_id) const;
  /// The job holding a loop, or "".
  std::string job_of_loop(const std::string& asset_id, const std::string& loop_id) const;
  const LoopConfig* loop(const std::string& asset_id, const std::string& loop_id) const;
  std::size_t active_jobs() const;
  /// Final results of finished jobs, by job id.
  const std::map<std::string, wire::JobResult>& results() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sintonia::tuner
