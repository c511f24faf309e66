#include "sintonia/controller/experiment_supervisor.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace sintonia::controller {

std::string_view abort_reason_name(AbortReason r) {
  switch (r) {
    case AbortReason::kNone: return "none";
    case AbortReason::kOutputEnvelope: return "output_envelope";
    case AbortReason::kSaturationTime: return "saturation_time";
    case AbortReason::kDuration: return "duration";
    case AbortReason::kMeasurementInvalid: return "measurement_invalid";
    case AbortReason::kOperator: return "operator";
    case AbortReason::kGainsCommitted: return "gains_committed";
    case AbortReason::kLevelSwitchedOff: return "level_switched_off";
    case AbortReason::kPlantRestarted: return "plant_restarted";
  }
  return "unknown";
}

ExperimentSupervisor::ExperimentSupervisor(const AbortLimits& limits, double ts_s, std::int64_t length)
    : limits_(limits), ts_s_(ts_s), length_(length) {
  auto fail = [](const std::string& m) { throw std::invalid_argument(m); };
  std::ostringstream os;
  if (!std::isfinite(ts_s) || ts_s <= 0.0) {
    os << "ts_s must be finite and > 0 (got " << ts_s << ")";
    fail(os.str());
  }
  if (!std::isfinite(limits.output_min) || !std::isfinite(limits.output_max) ||
      !(limits.output_min < limits.output_max)) {
    os << "output_min must be < output_max, both finite (got [" << limits.output_min << ", "
       << limits.output_max << "])";
    fail(os.str());
  }
  if (!std::isfinite(limits.max_saturation_s) || limits.max_saturation_s < 0.0) {
    os << "max_saturation_s must be finite and >= 0 (got " << limits.max_saturation_s << ")";
    fail(os.str());
  }
  if (!std::isfinite(limits.max_duration_s) || limits.max_duration_s <= 0.0) {
    os << "max_duration_s must be finite and > 0 (got " << limits.max_duration_s << ")";
    fail(os.str());
  }
  if (length < 1) {
    os << "length must be >= 1 sample (got " << length << ")";
    fail(os.str());
  }
  // Huge limits mean "none": saturate the sample counts instead of overflowing llround.
  const auto to_samples = [](double ratio) {
    return ratio >= 9.0e18 ? std::numeric_limits<std::int64_t>::max() : static_cast<std::int64_t>(std::llround(ratio));
  };
  max_sat_samples_ = to_samples(limits.max_saturation_s / ts_s);
  max_samples_ = std::max<std::int64_t>(1, to_samples(limits.max_duration_s / ts_s));
}

Decision ExperimentSupervisor::observe(std::int64_t k, double y, bool saturated) noexcept {
  if (decision_.verdict != Verdict::kContinue) return decision_;
  sat_run_ = saturated ? sat_run_ + 1 : 0;
  Decision d;
  d.step = k;
  if (!std::isfinite(y)) {
    d.verdict = Verdict::kAborted;
    d.reason = AbortReason::kMeasurementInvalid;
    d.value = y;
  } else if (y < limits_.output_min || y > limits_.output_max) {
    d.verdict = Verdict::kAborted;
    d.reason = AbortReason::kOutputEnvelope;
    d.value = y;
  } else if (sat_run_ > max_sat_samples_) {
    d.verdict = Verdict::kAborted;
    d.reason = AbortReason::kSaturationTime;
    d.value = static_cast<double>(sat_run_) * ts_s_;
  } else if (k + 1 >= length_) {
    d.verdict = Verdict::kFinished;
  } else if (k + 1 >= max_samples_) {
    d.verdict = Verdict::kAborted;
    d.reason = AbortReason::kDuration;
    d.value = static_cast<double>(k + 1) * ts_s_;
  } else {
    return d;
  }
  decision_ = d;
  return decision_;
}

Decision ExperimentSupervisor::abort(std::int64_t k, AbortReason reason) noexcept {
  if (decision_.verdict != Verdict::kContinue) return decision_;
  decision_.verdict = Verdict::kAborted;
  decision_.reason = reason;
  decision_.step = k;
  return decision_;
}

std::string ExperimentSupervisor::describe() const {
  std::ostringstream os;
  const Decision& d = decision_;
  switch (d.reason) {
    case AbortReason::kNone:
      os << (d.verdict == Verdict::kFinished ? "finished" : "running");
      if (d.step >= 0) os << " at step " << d.step;
      return os.str();
    case AbortReason::kOutputEnvelope:
      os << "output " << d.value << " outside envelope [" << limits_.output_min << ", "
         << limits_.output_max << "]";
      break;
    case AbortReason::kSaturationTime:
      os << "in actuator saturation for " << d.value << " s (> max_saturation_s "
         << limits_.max_saturation_s << " s)";
      break;
    case AbortReason::kDuration:
      os << "ran " << d.value << " s (reached max_duration_s " << limits_.max_duration_s << " s)";
      break;
    case AbortReason::kMeasurementInvalid: os << "measurement not finite (" << d.value << ")"; break;
    case AbortReason::kOperator: os << "aborted by the operator"; break;
    case AbortReason::kGainsCommitted: os << "superseded by a gain commit"; break;
    case AbortReason::kLevelSwitchedOff: os << "the flight mode switched this level off"; break;
    case AbortReason::kPlantRestarted: os << "the plant restarted (its steps began again)"; break;
  }
  os << " at step " << d.step;
  return os.str();
}

}  // namespace sintonia::controller
