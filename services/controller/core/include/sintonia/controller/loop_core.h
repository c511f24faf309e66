#pragma once
// The pure core of one control loop: stepped explicitly by the node, it runs the loop's
// controller with one immutable committed gain set at a time, applies a newly committed set
// exactly at the next sample boundary (bumpless), and runs experiments under their abort limits.
//
// Threading: none here. The node hands committed sets over with offer() from the loop's own
// thread, typically after draining a GainMailbox (gain_mailbox.h) that other threads fill; no
// lock is held across step().

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "sintonia/control/controller.h"
#include "sintonia/controller/excitation.h"
#include "sintonia/controller/experiment_supervisor.h"
#include "sintonia/controller/gain_set.h"
#include "sintonia/controller/loop_spec.h"

namespace sintonia::controller {

enum class ExperimentKind : std::uint8_t {
  kOpenLoop,   // the generator replaces the control output u; the controller is frozen
  kClosedLoop  // the generator replaces the reference r; the controller runs
};

struct ExperimentPlan {
  std::string experiment_id;                 // non-empty, for the report
  ExperimentKind kind = ExperimentKind::kClosedLoop;
  std::shared_ptr<const Generator> signal;   // built (and so validated) by the caller
  AbortLimits limits;
  // false: the generator's value is the signal; true: it is added to the value at the start
  // (the last u for open loop, the reference of the first experiment step for closed loop).
  bool relative_to_start = false;
  // Load step: over experiment samples [load_from, load_to) the step reports load_admittance_s
  // (S; 0: none).
  std::int64_t load_from = 0;
  std::int64_t load_to = 0;
  double load_admittance_s = 0.0;
  // Samples the loop runs as it is (own reference and controller, not reported as experiment
  // samples) before experiment sample 0, so that a transient left by an earlier trial or a commit
  // decays. Then, for at most start_wait_max more samples, experiment sample 0 waits for the
  // sample nearest a rising crossing of the running reference through the signal's first value:
  // a sine trial on a loop that already follows that sine (the UPS's 60 Hz) then continues it
  // instead of jumping in phase, which a real inverter's reference never does. An operator abort
  // in either time ends the experiment before its first sample. Both 0: start at once.
  std::int64_t settle_steps = 0;
  std::int64_t start_wait_max = 0;
};

enum class ExperimentState : std::uint8_t { kIdle, kRunning, kFinished, kAborted };

// What happened to an experiment; reason_text is filled by experiment_report() (allocates).
struct ExperimentReport {
  std::string experiment_id;
  ExperimentState state = ExperimentState::kIdle;
  Decision decision;           // step = experiment sample index of the verdict
  std::int64_t start_step = -1;  // core step index of the first experiment sample
  std::int64_t end_step = -1;    // core step index at which the loop was back to normal
  std::uint64_t restored_version = 0;  // gain version in use when the loop was restored
};

// Everything the core did in one step: each level of a cascade publishes these.
struct LoopStep {
  std::int64_t step = 0;          // core step index (0, 1, ...)
  double reference = 0.0;         // the reference actually used (profile during closed-loop tests)
  double measurement = 0.0;       // y(k) as given
  double control = 0.0;           // u(k) applied, clamped to [u_min, u_max]
  double control_unclamped = 0.0; // before the clamp
  bool saturated = false;         // control != control_unclamped
  std::uint64_t version = 0;      // version of the gain set used for this step
  std::uint64_t hash = 0;         // its hash
  bool applied_commit = false;    // a newly offered set took effect at this step
  ExperimentState experiment = ExperimentState::kIdle;  // kFinished / kAborted on the step it ended
  double load_admittance_s = 0.0; // the experiment's load step while it lasts, else 0 (the node
                                  // draws admittance × the asset's load voltage)
};

class LoopCore {
 public:
  // Builds the controller from the declaration and the initial committed set (allocates).
  // Throws std::invalid_argument naming the field if the spec is invalid or the set does not
  // belong to the loop (loop_id, structure, length) or its values are rejected by check_values.
  LoopCore(LoopSpec spec, std::shared_ptr<const GainVersion> initial);

  // Hands over a committed set; it takes effect at the start of the next step(). A set offered
  // before an earlier one was applied supersedes it (latest wins). Returns false (and changes
  // nothing) if the set is null, of another loop or structure, of the wrong length, has a value
  // not finite or outside its declared bound, or is not newer than the set in use or pending.
  // Never throws, never allocates. The caller keeps the set referenced elsewhere too (the
  // GainBook's history does), so releasing it here never frees memory.
  bool offer(std::shared_ptr<const GainVersion> set) noexcept;

  // One sample: reference r(k), measurement y(k), scheduling value p(k) (LPV only).
  //   1. a pending set is applied: the controller's gains change with bumpless = true (the DF-I
  //      history of past errors and outputs is kept, so integral states carry over);
  //   2. during an experiment the supervisor checks y(k) and the saturation of the previous
  //      experiment sample; on abort the loop is restored before computing u(k);
  //   3. e = r − y and u = C(e, p) (FeedbackGain: u = r − K·y); open loop: u = signal(k);
  //   4. u is clamped to [u_min, u_max]. There is no anti-windup: the controller's history keeps
  //      the unclamped u, so a loop held at a limit winds up (an integrator or a resonant mode
  //      keeps growing behind the clamp) and leaves the limit late or not at all. Feeding the
  //      clamped u back would also give a PI with a zero integral gain a lasting offset after each
  //      saturation. A measured case, the three-pole UPS design: services/tuner/job/README.md,
  //      "Known gaps".
  // A commit arriving during an experiment aborts it (reason kGainsCommitted) at that step.
  // The gain change is in place (Controller::set_gains, noexcept, no allocation) together with
  // the swap of the immutable GainVersion the step reports: the classes have no state transfer
  // between two instances, which swapping a second, pre-built controller would need.
  // Never throws, never allocates.
  LoopStep step(double reference, double measurement, double schedule = 0.0) noexcept;

  // Bumpless (re)activation of a loop that was not stepped for a while (an outer loop switched
  // on by a flight mode): sets the controller's history as if it had held the output u0 with zero
  // error, so its first output continues from u0. Returns false (no change) for structures
  // without output history (P, feedback gain) or without the hook (LPV). Not for the step path.
  bool prepare_resume(double u0) noexcept;

  // Starts an experiment at the next step. Throws std::invalid_argument naming the field if one
  // is running, the signal is null, its ts_s differs from the loop's, or the limits are invalid.
  // With a moved-in plan a successful start allocates nothing (it may free the previous
  // experiment's signal), so the node may call it on the loop thread between steps.
  void start_experiment(ExperimentPlan plan);
  // Operator abort: takes effect at the next step (reason kOperator).
  void request_abort() noexcept { abort_requested_ = true; }
  // Immediate abort between steps (e.g. the cascade switched this level off): the loop is
  // restored now and the report carries `reason`. No effect without a running experiment.
  void abort_experiment(AbortReason reason) noexcept;
  bool experiment_running() const noexcept { return running_; }
  // An open-loop experiment is running: this loop's controller is frozen and the levels above it
  // in a cascade drive nothing (the node holds them, see ControllerNode::on_output).
  bool open_loop_experiment_running() const noexcept {
    return running_ && settle_left_ == 0 && plan_.kind == ExperimentKind::kOpenLoop;
  }
  // The last experiment's report with reason_text (e.g. "output 1.2 outside envelope [-1, 1] at
  // step 37"). Allocates: call it off the real-time path.
  ExperimentReport experiment_report(std::string* reason_text = nullptr) const;

  const LoopSpec& spec() const noexcept { return spec_; }
  // The set used by the last step (or the initial one before any step).
  const std::shared_ptr<const GainVersion>& active() const noexcept { return current_; }
  const std::shared_ptr<const GainVersion>& pending() const noexcept { return pending_; }
  const control::Controller& controller() const noexcept { return *controller_; }
  std::int64_t steps() const noexcept { return k_; }

 private:
  void restore(ExperimentState state) noexcept;

  LoopSpec spec_;
  std::unique_ptr<control::Controller> controller_;
  std::shared_ptr<const GainVersion> current_;
  std::shared_ptr<const GainVersion> pending_;
  std::int64_t k_ = 0;
  double last_u_ = 0.0;

  // Experiment.
  ExperimentPlan plan_;
  std::optional<ExperimentSupervisor> supervisor_;
  ExperimentReport report_;
  bool running_ = false;
  bool abort_requested_ = false;
  bool last_exp_saturated_ = false;
  std::int64_t exp_k_ = 0;
  std::int64_t settle_left_ = 0;   // samples still to run as usual before experiment sample 0
  std::int64_t start_waited_ = 0;  // samples waited for the reference's crossing after settling
  double start_value_ = 0.0;
  double last_r_ = 0.0;  // the reference given to the previous step
};

}  // namespace sintonia::controller
