#pragma once
// Abort limits of an experiment and the per-step decision continue / finish / abort.

#include <cstdint>
#include <string>
#include <string_view>

namespace sintonia::controller {

// Limits every experiment carries. Time limits are converted to samples with ts_s.
struct AbortLimits {
  double output_min = -1.0;          // measured output envelope: abort when y < output_min
  double output_max = 1.0;           //   or y > output_max (strict); output_min < output_max
  double max_saturation_s = 0.0;     // ≥ 0: longest continuous time allowed in actuator saturation
  double max_duration_s = 60.0;      // > 0: hard cap on the experiment's run time
};

enum class Verdict : std::uint8_t { kContinue, kFinished, kAborted };

enum class AbortReason : std::uint8_t {
  kNone,
  kOutputEnvelope,      // y left [output_min, output_max]
  kSaturationTime,      // more than max_saturation_s continuously in saturation
  kDuration,            // the run reached max_duration_s before the signal ended
  kMeasurementInvalid,  // y is NaN or infinite
  kOperator,            // abort requested by the operator
  kGainsCommitted,      // a gain commit landed during the experiment
  kLevelSwitchedOff,    // a flight mode switched the experiment's cascade level off
  kPlantRestarted       // the plant's steps began again (a new plant process)
};
std::string_view abort_reason_name(AbortReason r);

struct Decision {
  Verdict verdict = Verdict::kContinue;
  AbortReason reason = AbortReason::kNone;
  std::int64_t step = -1;  // the experiment sample index k at which the verdict was reached
  double value = 0.0;      // the offending measurement, or the saturated time [s]
};

// One supervisor per experiment run. observe() is called once per sample, in order k = 0, 1, ...
//   saturation run: n_sat(k) = n_sat(k−1) + 1 if saturated(k) else 0;
//   abort kSaturationTime at the first k with n_sat(k) > round(max_saturation_s / ts_s)
//     (so max_saturation_s = 0 trips on the first saturated sample);
//   abort kOutputEnvelope at the first k with y(k) outside the envelope;
//   abort kDuration when k + 1 > round(max_duration_s / ts_s) while the signal is still running;
//   finished when k + 1 == length (the last sample of the signal was applied).
// Precedence at one step: invalid measurement, envelope, saturation, finished, duration.
// Once a verdict other than kContinue is returned, later calls return the same decision.
class ExperimentSupervisor {
 public:
  // Throws std::invalid_argument naming the field: ts_s > 0, finite output_min < output_max,
  // max_saturation_s ≥ 0, max_duration_s > 0, length ≥ 1.
  ExperimentSupervisor(const AbortLimits& limits, double ts_s, std::int64_t length);

  // Never throws, never allocates.
  Decision observe(std::int64_t k, double y, bool saturated) noexcept;
  // Abort from outside the limits (operator, superseding commit) at sample k; no effect once
  // stopped.
  Decision abort(std::int64_t k, AbortReason reason = AbortReason::kOperator) noexcept;

  const Decision& decision() const noexcept { return decision_; }
  std::int64_t saturation_limit_samples() const noexcept { return max_sat_samples_; }
  std::int64_t duration_limit_samples() const noexcept { return max_samples_; }

  // "output 1.5 outside envelope [-1, 1] at step 42", "in saturation for 0.012 s (> 0.01 s) at
  // step 9", ... (allocates; for reports, not for the step).
  std::string describe() const;

 private:
  AbortLimits limits_;
  double ts_s_;
  std::int64_t length_;
  std::int64_t max_sat_samples_;
  std::int64_t max_samples_;
  std::int64_t sat_run_ = 0;
  Decision decision_;
};

}  // namespace sintonia::controller
