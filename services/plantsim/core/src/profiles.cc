#include "sintonia/plantsim/profiles.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "sintonia/plantsim/check.h"

namespace sintonia::plantsim {

SinusoidProfile::SinusoidProfile(double lo, double hi, double period_s, double ts_s,
                                 double phase_rad)
    : lo_(lo), hi_(hi), period_s_(period_s), ts_s_(ts_s), phase_rad_(phase_rad) {
  detail::require_finite("lo", lo);
  detail::require_finite("hi", hi);
  if (lo > hi) detail::require_less_equal("lo", lo, "hi", hi);
  detail::require_positive("period_s", period_s);
  detail::require_positive("ts_s", ts_s);
  detail::require_finite("phase_rad", phase_rad);
}

SinusoidProfile SinusoidProfile::lpv_identification(double ts_s) {
  return SinusoidProfile(0.4, 1.6, 90.0, ts_s);
}

SinusoidProfile SinusoidProfile::lpv_test(double ts_s) {
  return SinusoidProfile(0.4, 1.6, 80.0, ts_s);
}

double SinusoidProfile::at_sample(std::int64_t k) const {
  return at_time(static_cast<double>(k) * ts_s_);
}

double SinusoidProfile::at_time(double t_s) const {
  const double mid = 0.5 * (hi_ + lo_);
  const double amp = 0.5 * (hi_ - lo_);
  return mid + amp * std::sin(2.0 * std::numbers::pi * t_s / period_s_ + phase_rad_);
}

OneMinusCosineGust::OneMinusCosineGust(double amplitude_m_s, double start_s, double duration_s)
    : amplitude_m_s_(amplitude_m_s), start_s_(start_s), duration_s_(duration_s) {
  detail::require_finite("gust_amplitude_m_s", amplitude_m_s);
  detail::require_non_negative("gust_start_s", start_s);
  detail::require_positive("gust_duration_s", duration_s);
}

double OneMinusCosineGust::at_time(double t_s) const {
  if (amplitude_m_s_ == 0.0 || t_s < start_s_ || t_s > start_s_ + duration_s_) return 0.0;
  return 0.5 * amplitude_m_s_ *
         (1.0 - std::cos(2.0 * std::numbers::pi * (t_s - start_s_) / duration_s_));
}

LoadStepSchedule::LoadStepSchedule(double initial_s) : LoadStepSchedule(initial_s, {}) {}

LoadStepSchedule::LoadStepSchedule(double initial_s, std::vector<LoadStep> steps)
    : initial_s_(initial_s), steps_(std::move(steps)) {
  detail::require_non_negative("load_admittance_s", initial_s);
  for (std::size_t i = 0; i < steps_.size(); ++i) {
    const std::string prefix = "load_steps[" + std::to_string(i) + "]";
    const auto sample = static_cast<double>(steps_[i].sample);
    if (steps_[i].sample < 0) detail::require_non_negative(prefix + ".sample", sample);
    if (i > 0 && steps_[i].sample <= steps_[i - 1].sample) {
      throw std::invalid_argument(prefix + ".sample must be > load_steps[" + std::to_string(i - 1) +
                                  "].sample (got " + std::to_string(steps_[i].sample) +
                                  " <= " + std::to_string(steps_[i - 1].sample) + ")");
    }
    detail::require_non_negative(prefix + ".admittance_s", steps_[i].admittance_s);
  }
}

LoadStepSchedule LoadStepSchedule::step_and_back(double initial_s, double stepped_s,
                                                 std::int64_t at_sample,
                                                 std::int64_t back_sample) {
  std::vector<LoadStep> steps{{at_sample, stepped_s}};
  if (back_sample >= 0) steps.push_back({back_sample, initial_s});
  return LoadStepSchedule(initial_s, std::move(steps));
}

std::int64_t LoadStepSchedule::sample_of_time(double t_s, double fs_hz) {
  return std::llround(t_s * fs_hz);
}

double LoadStepSchedule::admittance_at(std::int64_t k) const {
  // the first step strictly after k; the one before it (if any) is in force at k
  const auto it = std::upper_bound(steps_.begin(), steps_.end(), k,
                                   [](std::int64_t s, const LoadStep& st) { return s < st.sample; });
  return it == steps_.begin() ? initial_s_ : std::prev(it)->admittance_s;
}

std::vector<double> LoadStepSchedule::distinct_admittances() const {
  std::vector<double> out{initial_s_};
  for (const auto& st : steps_) {
    if (std::find(out.begin(), out.end(), st.admittance_s) == out.end()) {
      out.push_back(st.admittance_s);
    }
  }
  return out;
}

}  // namespace sintonia::plantsim
