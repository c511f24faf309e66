#pragma once
// The job engine's inputs (loop configuration, datasets) and outputs (actions the shell carries
// out). Everything here is plain data in wire or core types: the DDS shell only translates.
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <variant>
#include <vector>

#include "sintonia/controller/loop_spec.h"
#include "sintonia/tuner/data_quality.h"
#include "sintonia/wire/types.h"

namespace sintonia::tuner {

/// What the engine knows about one loop: its descriptor (class, ts_s, allowed requesters), the
/// controller's declaration (gain names, bounds, structure constants) and the active gain set as
/// last seen (the shell mirrors GainState into the engine with JobEngine::set_active_gains).
struct LoopConfig {
  wire::LoopDescriptor descriptor;
  controller::LoopSpec spec;
  wire::GainSet active;
};

/// A recorded dataset of one loop over one experiment (the recorder's DatasetReply + chunks).
struct Dataset {
  std::string experiment_id;
  std::string loop_id;
  std::vector<double> reference, measurement, control, schedule;
  std::uint64_t expected_samples = 0, received_samples = 0, gap_count = 0;
};

// ------------------------------------------------------------------------------------ actions
/// How long a job's lease on its loops runs from each of its commands (GainRequest.lease_s); the
/// recovery of an interrupted job uses kRecoveryLeaseS.
inline constexpr double kRecoveryLeaseS = 60.0;

struct StartExperiment {
  std::string job_id, asset_id, loop_id, experiment_id;
  wire::ExperimentDesign design;
  double lease_s = kRecoveryLeaseS;
};
struct StopExperiment {
  std::string job_id, asset_id, loop_id, experiment_id, reason;
};
struct RequestDataset {
  std::string job_id, asset_id, loop_id, experiment_id;
};
/// The engine's gain-service requests are wire::GainRequests on behalf of job_id (which holds the
/// loop's lease): LEASE takes the lease; STAGE carries the complete candidate set; COMMIT names the
/// staged set (gains.version, gains.hash: the stage reply's staged identity) and the expected
/// active version; DISCARD the expected version; ROLLBACK the target version (the version active
/// when the job started); RELEASE gives the lease back. req.request_id (empty: the shell makes one)
/// is the same for a resend of the same request, so that one carried out before a lost reply is
/// not carried out twice (the controller records commit and rollback ids durably). The shell fills
/// req.requester and req.sent_ns. gain_request() sets the loop (asset_id, loop_id, and the same in
/// gains), job_id, action and lease_s.
inline wire::GainRequest gain_request(const std::string& job_id, wire::GainAction action, const std::string& asset_id,
                                      const std::string& loop_id, double lease_s = kRecoveryLeaseS) {
  wire::GainRequest g;
  g.asset_id = g.gains.asset_id = asset_id;
  g.loop_id = g.gains.loop_id = loop_id;
  g.action = action;
  g.job_id = job_id;
  g.lease_s = lease_s;
  return g;
}

/// The gain service's answer to a GainRequest (or its absence).
struct GainReplyEvent {
  std::string asset_id, loop_id, request_id;
  wire::GainAction action = wire::GainAction::GAIN_STAGE;
  bool answered = false;               // false: no reply within the call's timeout
  wire::ReplyStatus status = wire::ReplyStatus::STATUS_ERROR;
  std::string reason;
  std::uint64_t active_version = 0, active_hash = 0;
  std::uint64_t staged_version = 0, staged_hash = 0;
  bool ok() const { return answered && status == wire::ReplyStatus::STATUS_OK; }
};
struct PublishStatus {
  wire::JobStatus status;
};
struct PublishResult {
  wire::JobResult result;
};

/// One loop's gain versions in a journal record.
struct JournalLoop {
  std::string loop_id;
  std::uint64_t pre_job_version = 0;    // active when the job started
  std::uint64_t committed_version = 0;  // committed by this job and confirmed by the gain service (0: none)
  bool gain_command_in_flight = false;  // a stage/commit was sent and its reply not yet seen
  std::uint64_t commit_in_flight_version = 0;  // a commit was sent, reply not seen: the version it makes
  bool operator==(const JournalLoop&) const = default;
};

/// One record per job transition (proto: idl/proto/journal.proto, sintonia.journal.JobRecord).
struct JournalRecord {
  std::uint64_t seq = 0;                // per-engine sequence, +1 per record
  std::string job_id, requester, asset_id, recipe;
  std::string request_id;               // of the TuningRequest that started the job
  std::vector<std::string> loop_ids;
  wire::ApplyPolicy policy = wire::ApplyPolicy::APPLY_LOG_ONLY;
  wire::JobPhase phase = wire::JobPhase::PHASE_QUEUED;
  std::uint32_t step = 0;               // recipe step index
  std::vector<JournalLoop> loops;
  std::string experiment_in_flight;     // empty when none
  std::string experiment_loop_id;
  bool final = false;                   // the job ended (DONE, FAILED, ABORTED, ROLLED_BACK)
  std::string reason;
  bool operator==(const JournalRecord&) const = default;
};
struct WriteJournal {
  JournalRecord record;
};

/// A trial trace for the report's plots: reference, output, reference-model output, control.
struct TrialTrace {
  std::string name;
  std::string loop_id;
  double ts_s = 0.0;
  std::vector<double> reference, output, model_output, control;
};

/// Figures of one recipe step.
struct StepReport {
  std::string name, loop_id, method, outcome;   // outcome: "committed", "logged", "validated", "refused: ..."
  wire::GainSet old_gains, new_gains;
  double jmr_before = std::numeric_limits<double>::quiet_NaN();     // measured on the step's trial, old gains
  double jmr_after = std::numeric_limits<double>::quiet_NaN();      // measured on the guarded/validation trial
  double jmr_predicted = std::numeric_limits<double>::quiet_NaN();  // ARX prediction, candidate
  double jmr_predicted_current = std::numeric_limits<double>::quiet_NaN();
  double jvr = std::numeric_limits<double>::quiet_NaN();
  double condition_number = std::numeric_limits<double>::quiet_NaN();
  double k_flexible = std::numeric_limits<double>::quiet_NaN();
  DataQuality quality;
  bool verified = false;
  std::string verification;                     // the verifier's reason or a summary
  double max_pole_modulus = std::numeric_limits<double>::quiet_NaN();
  std::size_t arx_order = 0;
  std::vector<wire::NamedValue> figures;        // extra figures (e.g. envelope)
};

struct JobReport {
  std::string job_id, asset_id, recipe, requester;
  wire::ApplyPolicy policy = wire::ApplyPolicy::APPLY_LOG_ONLY;
  wire::JobPhase final_phase = wire::JobPhase::PHASE_QUEUED;
  std::string reason;
  std::vector<StepReport> steps;
  std::vector<TrialTrace> trials;
};
struct WriteReport {
  JobReport report;
};

using Action = std::variant<StartExperiment, StopExperiment, RequestDataset, wire::GainRequest, PublishStatus,
                            PublishResult, WriteJournal, WriteReport>;

/// "PHASE_DONE" etc.
std::string phase_name(wire::JobPhase p);

}  // namespace sintonia::tuner
