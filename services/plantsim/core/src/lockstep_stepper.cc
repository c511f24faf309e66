#include "sintonia/plantsim/lockstep_stepper.h"

#include <cmath>
#include <stdexcept>

namespace sintonia::plantsim {

LockstepStepper::LockstepStepper(Plant& plant, Publish publish, std::int64_t step_limit)
    : plant_(plant), publish_(std::move(publish)), step_limit_(step_limit),
      y_(plant.num_outputs(), 0.0) {
  if (!publish_) throw std::invalid_argument("publish must be a callable (got an empty function)");
}

void LockstepStepper::start() {
  plant_.reset();
  step_ = 0;
  counters_ = {};
  started_ = true;
  publish_current();
}

void LockstepStepper::republish() {
  if (started_) publish_(step_, std::llround(static_cast<double>(step_) * plant_.ts_s() * 1e9), y_);
}

void LockstepStepper::publish_current() {
  plant_.outputs(y_);
  republish();
}

ActuationStatus LockstepStepper::on_actuation(std::int64_t step, std::span<const double> u) {
  if (!started_) {
    ++counters_.not_started;
    return ActuationStatus::kNotStarted;
  }
  // the tag is judged before the payload: a late duplicate is a duplicate whatever it carries
  if (step == step_ - 1) {
    ++counters_.duplicate;
    return ActuationStatus::kDuplicate;
  }
  if (step < step_ - 1) {
    ++counters_.stale;
    return ActuationStatus::kStale;
  }
  if (step > step_) {
    ++counters_.future;
    return ActuationStatus::kFuture;
  }
  if (finished()) {
    ++counters_.finished;
    return ActuationStatus::kFinished;
  }
  if (u.size() != plant_.num_inputs()) {
    ++counters_.wrong_size;
    return ActuationStatus::kWrongSize;
  }
  for (double v : u) {
    if (!std::isfinite(v)) {
      ++counters_.non_finite;
      return ActuationStatus::kNonFinite;
    }
  }
  plant_.advance(u);
  ++step_;
  ++counters_.advanced;
  publish_current();
  return ActuationStatus::kAdvanced;
}

}  // namespace sintonia::plantsim
