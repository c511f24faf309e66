#pragma once
// The job engine's state (JobEngine::Impl) and the helpers its parts share; private to the job
// library. The parts:
//   job_engine.cc      the events: JobEngine's public handlers
//   job_lifecycle.cc   status and journal outputs, experiments and steps, the ending (rollback, finish)
//   tune_step.cc       a tuning step: solve, verify, apply per policy
//   validate_step.cc   a validation step, and the guarded trial's live samples
//   job_helpers.cc     the helpers below
#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "sintonia/controller/lease.h"
#include "sintonia/signal/transfer_function.h"
#include "sintonia/tuner/job_engine.h"
#include "sintonia/tuner/recipe.h"
#include "sintonia/tuner/verification.h"
#include "sintonia/vrft/design.h"

namespace sintonia::tuner {
namespace detail {

using signal::TransferFunction;

std::string key(const std::string& asset, const std::string& loop);
std::string num(double v);
/// First non-finite number of an experiment design, named by its field under `prefix`, or "".
std::string first_non_finite(const wire::ExperimentDesign& e, const std::string& prefix);
/// First non-finite number of the request, named by its field, or "".
std::string first_non_finite(const wire::TuningRequest& r);
/// Td's output for a trial whose loop starts at rest at `rest`: rest + Td (r - rest), the filter
/// from rest (see operating_point).
std::vector<double> filtered(const TransferFunction& td, const std::vector<double>& r, double rest);
/// mean[(y - Td r)^2], Td's output as above.
double measured_jmr(const TransferFunction& td, const std::vector<double>& r, const std::vector<double>& y,
                    double rest);
/// Whether the step's trials start at rest at their first output (LPV), and that rest point (else 0).
bool at_operating_point(const RecipeStep& st);
double operating_point(const RecipeStep& st, const std::vector<double>& x);
std::vector<double> minus(const std::vector<double>& x, double x0);
bool closed_loop_excitation(wire::ExcitationKind k);
/// The controller's zeros as figures: zero_<i>_re, zero_<i>_im, max_zero_modulus, min_zero_real_part.
void zeros_figures(const TransferFunction& c, std::vector<wire::NamedValue>& figures);

enum class Wait {
  kNone, kLease, kExpAck, kExpEnd, kDataset, kApproval, kStage, kCommit, kGuardAck, kGuardEnd, kGuardDataset, kRollback
};

/// Whether the job waits on an experiment it started (its ack or its end, tuning or guarded trial).
bool experiment_in_flight(Wait w);

// Resends of a rollback that got no reply (each one is a whole call with its own timeout).
inline constexpr int kRollbackAttempts = 8;

}  // namespace detail

struct JobEngine::Impl {
  using Wait = detail::Wait;
  using JobPhase = wire::JobPhase;
  using TransferFunction = signal::TransferFunction;
  struct Job {
    wire::TuningRequest req;
    Recipe recipe;
    std::vector<std::string> loop_ids;
    std::map<std::string, wire::GainSet> pre_job;     // loop_id -> active set at start
    std::map<std::string, std::uint64_t> committed;   // loop_id -> version this job committed
    std::size_t step = 0;
    JobPhase phase = JobPhase::PHASE_QUEUED;
    Wait wait = Wait::kNone;
    std::string experiment_id, experiment_loop;
    double experiment_started_s = 0.0, started_s = 0.0;
    int experiment_seq = 0;
    // The current step's candidate.
    std::vector<double> values;
    std::vector<double> e_pre;                        // r - y of the step's trial (guard baseline)
    TransferFunction t_pred;                          // predicted closed loop of the candidate
    std::map<std::size_t, TransferFunction> step_td;  // Td (k applied) per tuned step
    std::optional<GuardedTrialMonitor> monitor;
    std::optional<GuardedTrialMonitor> fresh_monitor;  // the monitor before any sample
    bool streamed = false;
    // The trial's sample stream: judged live only while complete from the trial's first sample.
    std::int64_t trial_start_step = -1;               // from the experiment's ack
    std::uint64_t experiment_incarnation = 0;         // the controller process running it (ack)
    std::int64_t stream_first_step = -1, stream_next_step = -1;
    bool stream_broken = false;
    std::string gain_loop;                            // loop of the stage/commit in flight
    std::uint64_t staged_version = 0, staged_hash = 0;  // the stage reply's staged set
    std::set<std::string> pending_leases;
    int gain_seq = 0;                                 // request ids job_id-g<seq>
    std::map<std::string, wire::GainRequest> rollbacks_sent;  // loop_id -> the rollback (resent as is)
    std::map<std::string, int> rollback_attempts;
    std::vector<StepReport> reports;
    std::vector<TrialTrace> trials;
    // The tracking error r - y of the last validation trial per loop (a later guard's baseline).
    std::map<std::string, std::vector<double>> validation_error;
    std::map<std::string, double> validation_jmr;
    // A validation step's datasets as they arrive (its own loop's, the bus loop's).
    std::optional<Dataset> step_data, bus_data;
    // Ending: waiting for the rollbacks.
    bool ending = false;
    JobPhase final_phase = JobPhase::PHASE_FAILED;
    std::string final_reason;
    std::set<std::string> pending_rollbacks;
    bool await_commit_reply = false;  // ended while a commit was in flight
  };

  EngineOptions opt;
  std::map<std::string, LoopConfig> loops;     // key(asset, loop)
  std::map<std::string, std::string> holder;   // key(asset, loop) -> job_id
  std::map<std::string, Job> jobs;             // job_id
  std::map<std::string, std::string> experiment_job;  // experiment id -> job id
  std::map<std::string, wire::JobResult> results;
  std::map<std::string, std::string> restored_request;  // job_id -> request id, of jobs ended before a restart
  std::map<std::string, std::uint64_t> incarnation;  // key(asset, loop) -> GainState.incarnation
  std::uint64_t journal_seq = 0;

  // A job's lease on its loops runs from each command for its whole timeout and a minute more.
  static double lease_s(const Job& j) { return std::min(controller::kMaxLeaseS, j.req.job_timeout_s + 60.0); }
  wire::GainRequest gain_command(Job& j, wire::GainAction action, const std::string& loop_id) {
    wire::GainRequest g = gain_request(j.req.job_id, action, j.req.asset_id, loop_id, lease_s(j));
    g.req.request_id = j.req.job_id + "-g" + std::to_string(++j.gain_seq);
    return g;
  }

  LoopConfig& loop_of(const Job& j, const std::string& loop_id) {
    return loops.at(detail::key(j.req.asset_id, loop_id));
  }
  const RecipeStep& step_of(const Job& j) const { return j.recipe.steps[j.step]; }
  const std::string& tuned_loop(const Job& j) const { return j.loop_ids[step_of(j).loop_index]; }
  // The loop the step's guarded trial runs on and is judged by.
  const std::string& guard_loop(const Job& j) const {
    const RecipeStep& st = step_of(j);
    return st.guard_loop_index ? j.loop_ids[*st.guard_loop_index] : tuned_loop(j);
  }
  const std::string& guard_excited_loop(const Job& j) const {
    const RecipeStep& st = step_of(j);
    return j.loop_ids[st.guard_loop_index ? *st.guard_loop_index : st.excite_loop_index];
  }
  const TransferFunction& guard_td(const Job& j) const {
    return step_of(j).guard_loop_index ? step_of(j).guard_td : j.step_td.at(j.step);
  }

  // ------------------------------------------------------------------------------ outputs
  double progress(const Job& j) const;

  void status(const Job& j, const std::string& message, std::vector<Action>& out,
              std::vector<wire::NamedValue> figures = {});

  void journal(const Job& j, const std::string& reason, bool final, std::vector<Action>& out);

  void set_phase(Job& j, JobPhase p, Wait w, const std::string& message, std::vector<Action>& out,
                 std::vector<wire::NamedValue> figures = {});

  // ------------------------------------------------------------------------------ steps
  void start_experiment(Job& j, bool guard, double now_s, std::vector<Action>& out);

  void next_step(Job& j, double now_s, std::vector<Action>& out);

  // tune_step.cc: a tuning step.
  /// The step's dataset and its output y in deviations from the operating point y0.
  struct StepData {
    const Dataset& d;
    double y0;
    std::vector<double> y;
  };
  /// The design solved, and its Td (flexible: with the estimated k applied).
  struct Solved {
    vrft::DesignSpec design;
    vrft::VrftResult result;
    TransferFunction td;
  };
  void tune(Job& j, const Dataset& d, double now_s, std::vector<Action>& out);
  std::optional<Solved> solve(Job& j, const StepData& data, StepReport& rep, double now_s, std::vector<Action>& out);
  Verification verify(Job& j, const StepData& data, const Solved& s, StepReport& rep);
  void apply(Job& j, double now_s, std::vector<Action>& out);

  void stage(Job& j, std::vector<Action>& out);

  void validate_step(Job& j, const Dataset& d, const Dataset* bus, double now_s, std::vector<Action>& out);

  // The live stream of a guarded trial missed samples (its first, or between batches): the trial
  // is judged on its dataset instead, from a monitor that has seen nothing.
  void break_stream(Job& j);

  void guard_samples(Job& j, const std::vector<double>& r, const std::vector<double>& y, const std::vector<double>& u,
                     double now_s, std::vector<Action>& out);

  // ------------------------------------------------------------------------------ ending
  void end_job(Job& j, JobPhase final_phase, const std::string& reason, double now_s, std::vector<Action>& out);

  wire::GainRequest discard(Job& j, const std::string& loop_id);

  // Back to the version active when the job started. `expected`: the version the loop is on now
  // as far as the job knows (for a commit whose reply never came, the version it would have made).
  void rollback(Job& j, const std::string& loop_id, std::uint64_t expected, std::vector<Action>& out);

  void finish(Job& j, JobPhase final_phase, const std::string& reason, std::vector<Action>& out);

  Job* job_of_experiment(const std::string& experiment_id) {
    const auto it = experiment_job.find(experiment_id);
    if (it == experiment_job.end()) return nullptr;
    const auto jt = jobs.find(it->second);
    return jt == jobs.end() ? nullptr : &jt->second;
  }
};

}  // namespace sintonia::tuner
