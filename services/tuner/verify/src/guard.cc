#include "sintonia/tuner/guard.h"

#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace sintonia::tuner {

GuardedTrialMonitor::GuardedTrialMonitor(const GuardOptions& opt, std::vector<double> baseline_error)
    : opt_(opt), baseline_(std::move(baseline_error)) {
  if (!(opt.ts_s > 0.0)) throw std::invalid_argument("ts_s must be > 0 (got " + std::to_string(opt.ts_s) + ")");
  if (!(opt.divergence_ratio > 0.0))
    throw std::invalid_argument("divergence_ratio must be > 0 (got " + std::to_string(opt.divergence_ratio) + ")");
  if (!(opt.error_floor >= 0.0))
    throw std::invalid_argument("error_floor must be >= 0 (got " + std::to_string(opt.error_floor) + ")");
  if (!(opt.max_saturation_s >= 0.0))
    throw std::invalid_argument("max_saturation_s must be >= 0 (got " + std::to_string(opt.max_saturation_s) + ")");
  if (!(opt.u_min < opt.u_max)) throw std::invalid_argument("u_min must be < u_max");
  for (double e : baseline_)
    if (!std::isfinite(e)) throw std::invalid_argument("baseline_error must be finite");
}

GuardedTrialMonitor::GuardedTrialMonitor(const GuardOptions& opt, const signal::TransferFunction& predicted_closed_loop)
    : GuardedTrialMonitor(opt, std::vector<double>{}) {
  if (!predicted_closed_loop.is_proper())
    throw std::invalid_argument("predicted_closed_loop must be proper");
  predicted_.emplace(predicted_closed_loop);
}

GuardVerdict GuardedTrialMonitor::step(double r, double y, double u) noexcept {
  if (verdict_.decision == GuardDecision::kRollback) return verdict_;
  const std::size_t k = k_++;
  auto trip = [&](const char* what) {
    verdict_.decision = GuardDecision::kRollback;
    verdict_.sample = k;
    verdict_.reason = what;  // short literal; details are added by the caller's report
    return verdict_;
  };
  if (!std::isfinite(r) || !std::isfinite(y) || !std::isfinite(u)) return trip("divergence: non-finite signal");
  if (opt_.output_limit > 0.0 && std::abs(y) > opt_.output_limit) return trip("output limit: |y| > output_limit");
  const double e = r - y;
  cum_e2_ += e * e;
  if (predicted_) {
    if (k == 0 && opt_.rest_at_first_measurement) rest_ = y;
    const double e_pred = (r - rest_) - predicted_->step(r - rest_);
    cum_base_ += e_pred * e_pred;
  } else if (k < baseline_.size()) {
    cum_base_ += baseline_[k] * baseline_[k];
  }
  if (cum_e2_ > opt_.divergence_ratio * cum_base_ + opt_.error_floor)
    return trip("divergence: cumulative squared tracking error exceeds divergence_ratio x the pre-job trial's");
  if (u <= opt_.u_min || u >= opt_.u_max) ++saturated_run_;
  else saturated_run_ = 0;
  if (opt_.max_saturation_s > 0.0 && static_cast<double>(saturated_run_) * opt_.ts_s > opt_.max_saturation_s)
    return trip("saturation: u at its limit longer than max_saturation_s");
  return verdict_;
}

std::vector<double> sliding_rms(const std::vector<double>& v, std::size_t window) {
  if (window == 0) throw std::invalid_argument("window must be >= 1 (got 0)");
  std::vector<double> out(v.size());
  double s = 0.0;
  for (std::size_t k = 0; k < v.size(); ++k) {
    s += v[k] * v[k];
    if (k >= window) s -= v[k - window] * v[k - window];
    const std::size_t n = std::min(k + 1, window);
    out[k] = std::sqrt(std::max(0.0, s) / static_cast<double>(n));
  }
  return out;
}

EnvelopeResult check_voltage_envelope(const std::vector<double>& rms, double ts_s, double nominal_rms,
                                      double t_step_s) {
  if (!(ts_s > 0.0)) throw std::invalid_argument("ts_s must be > 0 (got " + std::to_string(ts_s) + ")");
  if (!(nominal_rms > 0.0))
    throw std::invalid_argument("nominal_rms must be > 0 (got " + std::to_string(nominal_rms) + ")");
  EnvelopeResult res;
  for (std::size_t k = 0; k < rms.size(); ++k) {
    if (!std::isfinite(rms[k])) throw std::invalid_argument("rms[" + std::to_string(k) + "] is not finite");
    // Integer sample index of the instants avoids rounding at the band edges.
    const double t = static_cast<double>(k) * ts_s;
    if (t < t_step_s) continue;
    const double ratio = rms[k] / nominal_rms;
    const double dev_pct = std::abs(ratio - 1.0) * 100.0;
    res.worst_deviation_pct = std::max(res.worst_deviation_pct, dev_pct);
    res.value_pct_after_2s = ratio * 100.0;
    const double dt = t - t_step_s;
    if (dt < 0.1 - 1e-12) res.worst_deviation_first_100ms_pct = std::max(res.worst_deviation_first_100ms_pct, dev_pct);
    else res.worst_deviation_after_100ms_pct = std::max(res.worst_deviation_after_100ms_pct, dev_pct);
    if (dt >= 2.0 - 1e-12) {
      // fmin/fmax skip the NaN of "not judged yet".
      res.min_pct_after_2s = std::fmin(res.min_pct_after_2s, ratio * 100.0);
      res.max_pct_after_2s = std::fmax(res.max_pct_after_2s, ratio * 100.0);
    }
    char buf[200];
    if (res.ok && dev_pct > 30.0) {
      std::snprintf(buf, sizeof buf, "IEC 62040-3: RMS %.2f %% of nominal at t = %.4f s (step + %.4f s), band +/-30 %%",
                    ratio * 100.0, t, dt);
      res.ok = false;
      res.reason = buf;
    } else if (res.ok && dt >= 0.1 - 1e-12 && dev_pct > 10.0) {
      std::snprintf(buf, sizeof buf,
                    "IEC 62040-3: RMS %.2f %% of nominal at t = %.4f s (step + %.4f s), band +/-10 %% after 100 ms",
                    ratio * 100.0, t, dt);
      res.ok = false;
      res.reason = buf;
    } else if (res.ok && dt >= 2.0 - 1e-12 && (ratio < 0.87 || ratio > 1.06)) {
      std::snprintf(buf, sizeof buf, "IEEE 944: RMS %.2f %% of nominal at t = %.4f s (step + %.4f s), band 87-106 %% after 2 s",
                    ratio * 100.0, t, dt);
      res.ok = false;
      res.reason = buf;
    }
  }
  return res;
}

}  // namespace sintonia::tuner
