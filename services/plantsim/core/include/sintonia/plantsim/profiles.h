// Small pure profile objects: exogenous signals of the plants evaluated at a sample index (or at
// a time inside a sample, for the integrators). No state, no allocation when evaluated.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace sintonia::plantsim {

// p(t) = (hi + lo)/2 + (hi − lo)/2 · sin(2π t / period_s + phase_rad), t = k·ts_s at sample k.
// The LPV thesis (§4.1) schedules its plant with such a sinusoid between 0.4 and 1.6: period 90 s
// for the identification data, 80 s for the closed-loop test.
class SinusoidProfile {
 public:
  // Throws std::invalid_argument naming the field: lo, hi finite with lo <= hi ("lo", "hi");
  // period_s > 0 ("period_s"); ts_s > 0 ("ts_s"); phase_rad finite ("phase_rad").
  SinusoidProfile(double lo, double hi, double period_s, double ts_s, double phase_rad = 0.0);

  // The identification profile of the LPV thesis: lo 0.4, hi 1.6, period 90 s.
  static SinusoidProfile lpv_identification(double ts_s = 0.2);
  // The closed-loop test profile of the LPV thesis: lo 0.4, hi 1.6, period 80 s.
  static SinusoidProfile lpv_test(double ts_s = 0.2);

  double at_sample(std::int64_t k) const;
  double at_time(double t_s) const;

  double lo() const { return lo_; }
  double hi() const { return hi_; }
  double period_s() const { return period_s_; }
  double ts_s() const { return ts_s_; }
  double phase_rad() const { return phase_rad_; }

 private:
  double lo_, hi_, period_s_, ts_s_, phase_rad_;
};

// A "1 − cosine" gust (the discrete gust of MIL-F-8785C):
//   w(t) = amplitude/2 · (1 − cos(2π (t − start_s)/duration_s))  for start_s <= t <= start_s + duration_s,
//   w(t) = 0 otherwise. amplitude = 0 disables it.
class OneMinusCosineGust {
 public:
  OneMinusCosineGust() = default;
  // Throws std::invalid_argument naming the field: amplitude_m_s finite ("gust_amplitude_m_s"),
  // start_s finite and >= 0 ("gust_start_s"), duration_s > 0 ("gust_duration_s").
  OneMinusCosineGust(double amplitude_m_s, double start_s, double duration_s);

  double at_time(double t_s) const;

 private:
  double amplitude_m_s_ = 0.0;
  double start_s_ = 0.0;
  double duration_s_ = 1.0;
};

// One change of the load of the UPS: from sample `sample` on, the load admittance is
// `admittance_s` (siemens; 0 = no load, 0.2 S = the thesis's 5 Ω).
struct LoadStep {
  std::int64_t sample = 0;
  double admittance_s = 0.0;
};

// A piecewise-constant load admittance: initial_s before the first step, then the admittance of
// the last step whose sample is <= k. The step at sample k applies over [k·Ts, (k+1)·Ts), i.e.
// to the advance() from k to k+1.
class LoadStepSchedule {
 public:
  // A constant load.
  explicit LoadStepSchedule(double initial_s = 0.0);
  // Throws std::invalid_argument naming the field: initial_s finite and >= 0
  // ("load_admittance_s"); steps[i].sample >= 0 and strictly increasing ("load_steps[i].sample");
  // steps[i].admittance_s finite and >= 0 ("load_steps[i].admittance_s").
  LoadStepSchedule(double initial_s, std::vector<LoadStep> steps);

  // The thesis's load test: `initial_s`, `stepped_s` from sample at_sample, back to initial_s from
  // back_sample (back_sample < 0: never back). E.g. 0 → 0.2 S (5 Ω) at 30 ms = sample 648 at
  // 21.6 kHz.
  static LoadStepSchedule step_and_back(double initial_s, double stepped_s, std::int64_t at_sample,
                                        std::int64_t back_sample = -1);

  // The sample of time t_s at sampling frequency fs_hz, rounded to the nearest integer.
  static std::int64_t sample_of_time(double t_s, double fs_hz);

  // Admittance in S over [k·Ts, (k+1)·Ts). O(log steps), no allocation.
  double admittance_at(std::int64_t k) const;

  // The distinct admittances the schedule takes, initial first (used to precompute one exact
  // discretisation per load).
  std::vector<double> distinct_admittances() const;

  double initial_s() const { return initial_s_; }
  const std::vector<LoadStep>& steps() const { return steps_; }

 private:
  double initial_s_;
  std::vector<LoadStep> steps_;
};

}  // namespace sintonia::plantsim
