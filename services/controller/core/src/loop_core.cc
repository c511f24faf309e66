#include "sintonia/controller/loop_core.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "sintonia/controller/controller_factory.h"
#include "sintonia/controller/gain_book.h"

namespace sintonia::controller {

LoopCore::LoopCore(LoopSpec spec, std::shared_ptr<const GainVersion> initial) : spec_(std::move(spec)) {
  validate_loop_spec(spec_);
  if (!initial) throw std::invalid_argument("initial gain set must be given (got null)");
  if (initial->loop_id != spec_.loop_id) {
    throw std::invalid_argument("initial gain set loop_id must be '" + spec_.loop_id + "' (got '" +
                                initial->loop_id + "')");
  }
  if (initial->controller_class != spec_.controller_class) {
    throw std::invalid_argument("initial gain set structure must be " + std::string(controller_class_name(spec_.controller_class)) +
                                " (got " + std::string(controller_class_name(initial->controller_class)) + ")");
  }
  const GainStatus s = check_values(spec_, initial->values);
  if (!s.ok()) throw std::invalid_argument("initial gain set " + s.message);
  controller_ = make_controller(spec_, initial->values);
  current_ = std::move(initial);
}

bool LoopCore::offer(std::shared_ptr<const GainVersion> set) noexcept {
  if (!set || set->loop_id != spec_.loop_id || set->controller_class != spec_.controller_class ||
      set->values.size() != controller_->num_params()) {
    return false;
  }
  const std::uint64_t newest = pending_ ? pending_->version : current_->version;
  if (set->version <= newest) return false;
  // The book validated it; re-check the cheap part so a set offered around the book can never
  // leave the controller and the reported version apart.
  for (std::size_t i = 0; i < set->values.size(); ++i) {
    const double v = set->values[i];
    if (!std::isfinite(v) || v < spec_.bounds[i].min || v > spec_.bounds[i].max) return false;
  }
  pending_ = std::move(set);
  return true;
}

void LoopCore::start_experiment(ExperimentPlan plan) {
  if (running_) {
    throw std::invalid_argument("experiment_id '" + plan.experiment_id + "' cannot start: experiment '" +
                                plan_.experiment_id + "' is running on loop '" + spec_.loop_id + "'");
  }
  if (plan.experiment_id.empty()) throw std::invalid_argument("experiment_id must be non-empty");
  if (!plan.signal) throw std::invalid_argument("signal must be given (got null)");
  if (plan.settle_steps < 0) {
    throw std::invalid_argument("settle_steps must be >= 0 (got " + std::to_string(plan.settle_steps) + ")");
  }
  if (std::abs(plan.signal->ts_s() - spec_.ts_s) > 1e-12 * spec_.ts_s) {
    std::ostringstream os;
    os << "signal ts_s must equal the loop's ts_s " << spec_.ts_s << " (got " << plan.signal->ts_s() << ")";
    throw std::invalid_argument(os.str());
  }
  ExperimentSupervisor sup(plan.limits, spec_.ts_s, plan.signal->length());  // validates the limits
  plan_ = std::move(plan);
  supervisor_.emplace(sup);
  // The id is copied into reports by experiment_report(), off the loop thread's hot path, so a
  // start with a moved-in plan allocates nothing.
  report_.decision = Decision{};
  report_.start_step = -1;
  report_.end_step = -1;
  report_.restored_version = 0;
  report_.state = ExperimentState::kRunning;
  running_ = true;
  abort_requested_ = false;
  last_exp_saturated_ = false;
  exp_k_ = 0;
  settle_left_ = plan_.settle_steps;
  start_waited_ = 0;
}

bool LoopCore::prepare_resume(double u0) noexcept {
  auto* lin = dynamic_cast<control::LinearController*>(controller_.get());
  if (!lin || lin->den().size() <= 1) return false;
  lin->initialize_output(u0);
  last_u_ = u0;
  return true;
}

void LoopCore::abort_experiment(AbortReason reason) noexcept {
  if (!running_) return;
  report_.decision = supervisor_->abort(exp_k_, reason);
  restore(ExperimentState::kAborted);
}

void LoopCore::restore(ExperimentState state) noexcept {
  // Experiments never touch the gains or, in open loop, the controller (it is not stepped), so
  // restoring is handing u and r back to the controller and the external reference.
  running_ = false;
  report_.state = state;
  report_.end_step = (state == ExperimentState::kFinished) ? k_ + 1 : k_;
  report_.restored_version = current_->version;
}

LoopStep LoopCore::step(double r, double y, double p) noexcept {
  LoopStep out;
  out.step = k_;
  out.measurement = y;
  if (pending_) {
    // Validated at offer() (length, finite, bounds), so set_gains cannot refuse it; if it ever
    // did, the old set stays in use and is reported as such.
    if (controller_->set_gains(pending_->values, /*bumpless=*/true)) {
      current_.swap(pending_);
      out.applied_commit = true;
    }
    pending_.reset();
    if (running_ && out.applied_commit) {
      report_.decision = supervisor_->abort(exp_k_, AbortReason::kGainsCommitted);
      restore(ExperimentState::kAborted);
      out.experiment = ExperimentState::kAborted;
    }
  }

  double r_used = r;
  bool open_loop = false;
  double u_open = 0.0;
  bool finishing = false;
  const double r_before = last_r_;
  last_r_ = r;
  bool waiting = false;  // settling, or waiting for the crossing: the loop runs as it is
  if (running_ && exp_k_ == 0 && !abort_requested_) {
    if (settle_left_ > 0) {
      --settle_left_;
      waiting = true;
    } else if (start_waited_ < plan_.start_wait_max) {
      // Start at the sample nearest the rising crossing: the reference, extrapolated half a
      // sample on, has reached the signal's first value (a sampled sine crosses between samples).
      const double v0 = plan_.signal->value(0);
      waiting = !(r_before < v0 && r + 0.5 * (r - r_before) >= v0);
      if (waiting) ++start_waited_;
    }
  }
  if (running_ && !waiting) {
    const Decision d = abort_requested_ ? supervisor_->abort(exp_k_, AbortReason::kOperator)
                                        : supervisor_->observe(exp_k_, y, exp_k_ > 0 && last_exp_saturated_);
    if (d.verdict == Verdict::kAborted) {
      report_.decision = d;
      restore(ExperimentState::kAborted);
      out.experiment = ExperimentState::kAborted;
    } else {
      if (exp_k_ == 0) {
        report_.start_step = k_;
        start_value_ = (plan_.kind == ExperimentKind::kOpenLoop) ? last_u_ : r;
      }
      const double s = plan_.signal->value(exp_k_) + (plan_.relative_to_start ? start_value_ : 0.0);
      if (plan_.kind == ExperimentKind::kOpenLoop) {
        open_loop = true;
        u_open = s;
      } else {
        r_used = s;
      }
      out.experiment = ExperimentState::kRunning;
      if (exp_k_ >= plan_.load_from && exp_k_ < plan_.load_to) out.load_admittance_s = plan_.load_admittance_s;
      if (d.verdict == Verdict::kFinished) {
        report_.decision = d;
        finishing = true;
      }
      ++exp_k_;
    }
  }
  abort_requested_ = false;

  double u = 0.0;
  if (open_loop) {
    u = u_open;
  } else if (spec_.controller_class == ControllerClass::CTRL_FEEDBACK_GAIN) {
    u = r_used - controller_->step(y, p);
  } else {
    u = controller_->step(r_used - y, p);
  }
  const double clamped = std::clamp(u, spec_.u_min, spec_.u_max);
  out.reference = r_used;
  out.control_unclamped = u;
  out.control = clamped;
  out.saturated = clamped != u;
  if (running_) last_exp_saturated_ = out.saturated;
  if (finishing) {
    restore(ExperimentState::kFinished);
    out.experiment = ExperimentState::kFinished;
  }
  out.version = current_->version;
  out.hash = current_->hash;
  last_u_ = clamped;
  ++k_;
  return out;
}

ExperimentReport LoopCore::experiment_report(std::string* reason_text) const {
  if (reason_text) *reason_text = supervisor_ ? supervisor_->describe() : std::string("no experiment");
  ExperimentReport r = report_;
  r.experiment_id = plan_.experiment_id;
  return r;
}

}  // namespace sintonia::controller
