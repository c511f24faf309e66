#pragma once
// Guarded trial after a commit: a per-sample monitor that says continue or roll back, and the
// UPS RMS-voltage envelope checks (IEC 62040-3, IEEE 944).
#include <cstddef>
#include <limits>
#include <string>
#include <optional>
#include <vector>

#include "sintonia/signal/filter.h"
#include "sintonia/signal/transfer_function.h"

namespace sintonia::tuner {

struct GuardOptions {
  double ts_s = 0.0;                 // > 0
  /// Divergence: roll back when sum_{j<=k} e(j)^2 > divergence_ratio * sum_{j<=k} e_pre(j)^2 + error_floor
  /// (e = r - y; e_pre: the tracking error of the pre-job trial with the same reference, sample by
  /// sample; beyond its length the last cumulative value is used).
  double divergence_ratio = 4.0;     // > 0
  double error_floor = 1e-9;         // >= 0, avoids a zero baseline tripping on rounding
  /// Saturation: roll back when u stays outside (u_min, u_max) (at or beyond a limit) longer than
  /// max_saturation_s (0 = never).
  double u_min = -std::numeric_limits<double>::infinity();
  double u_max = std::numeric_limits<double>::infinity();
  double max_saturation_s = 0.0;
  /// Hard limit on |y| (0 = none).
  double output_limit = 0.0;
  /// The predicted baseline's loop starts at rest at the trial's first measurement y(0) (a loop at
  /// an operating point of a nonlinear plant), not at 0.
  bool rest_at_first_measurement = false;
};

enum class GuardDecision { kContinue, kRollback };

struct GuardVerdict {
  GuardDecision decision = GuardDecision::kContinue;
  std::string reason;                // empty while continuing
  std::size_t sample = 0;            // the sample that tripped it
};

/// Real-time safe after construction: step() does not allocate and does not throw.
class GuardedTrialMonitor {
 public:
  /// Throws std::invalid_argument naming "ts_s", "divergence_ratio", "error_floor",
  /// "max_saturation_s", "u_min"/"u_max" (u_min < u_max) or "baseline_error" (non-finite).
  GuardedTrialMonitor(const GuardOptions& opt, std::vector<double> baseline_error);
  /// Baseline from a prediction instead of a trial (for tuning steps whose own experiment was
  /// open loop, so no pre-job tracking error exists): e_pre(k) = (r(k) - y_rest) - (T (r - y_rest))(k),
  /// with T the predicted closed loop of the candidate (verify_candidate's model), filtered online
  /// from rest; y_rest = 0, or y(0) with rest_at_first_measurement.
  /// Throws std::invalid_argument as above, or naming "predicted_closed_loop" (improper).
  GuardedTrialMonitor(const GuardOptions& opt, const signal::TransferFunction& predicted_closed_loop);
  /// Once kRollback is returned, every later call returns the same verdict.
  GuardVerdict step(double r, double y, double u) noexcept;
  const GuardVerdict& verdict() const noexcept { return verdict_; }
  std::size_t samples() const noexcept { return k_; }
  double cumulative_error_sq() const noexcept { return cum_e2_; }
  double cumulative_baseline_sq() const noexcept { return cum_base_; }

 private:
  GuardOptions opt_;
  std::vector<double> baseline_;
  std::optional<signal::Filter> predicted_;
  double rest_ = 0.0;  // where the predicted loop starts at rest
  std::size_t k_ = 0;
  std::size_t saturated_run_ = 0;
  double cum_e2_ = 0.0;
  double cum_base_ = 0.0;
  GuardVerdict verdict_;
};

/// RMS over a sliding window of `window` samples (one fundamental cycle): rms[k] over
/// v[k-window+1 .. k]; for k < window-1 over the samples seen so far. Throws std::invalid_argument
/// naming "window" (0).
std::vector<double> sliding_rms(const std::vector<double>& v, std::size_t window);

struct EnvelopeResult {
  bool ok = true;
  std::string reason;                // which standard, when, the value and the band
  double worst_deviation_pct = 0.0;  // max |rms/nominal - 1| * 100 from the load step on
  double value_pct_after_2s = std::numeric_limits<double>::quiet_NaN();  // rms/nominal at the end
  /// The same deviation over [step, step + 100 ms) (IEC band 30 %) and from step + 100 ms on
  /// (IEC band 10 %); 0 when no sample falls there.
  double worst_deviation_first_100ms_pct = 0.0;
  double worst_deviation_after_100ms_pct = 0.0;
  /// min and max of rms/nominal * 100 from step + 2 s on (IEEE 944 band 87-106 %); NaN when the
  /// trace ends before step + 2 s (IEEE 944 then was not judged).
  double min_pct_after_2s = std::numeric_limits<double>::quiet_NaN();
  double max_pct_after_2s = std::numeric_limits<double>::quiet_NaN();
};

/// RMS-voltage envelope after a load step at t_step_s (times t = k ts_s):
///   IEC 62040-3: |rms/nominal - 1| <= 30 % from the step on, <= 10 % from t_step + 100 ms;
///   IEEE 944:    87 % <= rms/nominal <= 106 % from t_step + 2 s.
/// Samples before the step are not judged. Throws std::invalid_argument naming "ts_s",
/// "nominal_rms" (> 0) or "rms" (non-finite value).
EnvelopeResult check_voltage_envelope(const std::vector<double>& rms, double ts_s, double nominal_rms,
                                      double t_step_s);

}  // namespace sintonia::tuner
