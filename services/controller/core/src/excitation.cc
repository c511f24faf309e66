#include "sintonia/controller/excitation.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>

#include "sintonia/text/text.h"

namespace sintonia::controller {
namespace {

[[noreturn]] void fail(const std::string& field, const std::string& rule, double got) {
  std::ostringstream os;
  os << field << " must be " << rule << " (got " << got << ")";
  throw std::invalid_argument(os.str());
}

// Numbers in messages as an ostream prints them (6 significant digits).
std::string num(double v) { return text::num(v, 6); }

void check_ts(double ts_s) {
  if (!std::isfinite(ts_s) || ts_s <= 0.0) fail("ts_s", "finite and > 0", ts_s);
}

void check_amplitude(double amplitude) {
  if (!std::isfinite(amplitude) || amplitude <= 0.0) fail("amplitude", "finite and > 0", amplitude);
}

void check_peak(const char* what, double peak, const ExperimentBounds& b) {
  if (!(peak <= b.max_amplitude)) {
    fail(what, "<= max_amplitude = " + num(b.max_amplitude), peak);
  }
}

std::int64_t samples_for(double duration_s, double ts_s, const ExperimentBounds& b) {
  if (!std::isfinite(duration_s) || duration_s <= 0.0 || duration_s > b.max_duration_s) {
    fail("duration_s", "in (0, max_duration_s = " + num(b.max_duration_s) + "]", duration_s);
  }
  const auto n = static_cast<std::int64_t>(std::llround(duration_s / ts_s));
  if (n < 1) fail("duration_s", "at least one sample ts_s = " + num(ts_s), duration_s);
  return n;
}

void check_total_duration(std::int64_t length, double ts_s, const ExperimentBounds& b) {
  const double d = static_cast<double>(length) * ts_s;
  if (d > b.max_duration_s * (1.0 + 1e-12)) {
    fail("duration_s (total of the segments)", "<= max_duration_s = " + num(b.max_duration_s), d);
  }
}

void check_tone(const std::string& field, double f_hz, double ts_s) {
  const double nyquist = 0.5 / ts_s;
  if (!std::isfinite(f_hz) || f_hz <= 0.0 || f_hz >= nyquist) {
    fail(field, "in (0, " + num(nyquist) + ") Hz (Nyquist of ts_s)", f_hz);
  }
}

// Maximal-length taps (exponents t of x^t other than x^order and 1), Xilinx XAPP052.
const std::vector<int>& taps_for(int order) {
  static const std::vector<std::vector<int>> kTaps = {
      {},           {},           {1},           {2},           {3},        {3},
      {5},          {6},          {6, 5, 4},     {5},           {7},        {9},
      {6, 4, 1},    {4, 3, 1},    {5, 3, 1},     {14},          {15, 13, 4}, {14},
      {11},         {6, 2, 1},    {17}};
  return kTaps[static_cast<std::size_t>(order)];
}

std::int64_t segment_of(const std::vector<std::int64_t>& ends, std::int64_t k) {
  return std::upper_bound(ends.begin(), ends.end(), k) - ends.begin();
}

}  // namespace

// ---- MultiSine ----
MultiSine::MultiSine(MultiSineSpec spec, const ExperimentBounds& bounds)
    : spec_(std::move(spec)) {
  check_ts(spec_.ts_s);
  if (spec_.tones_hz.empty()) fail("tones_hz (count)", ">= 1", 0.0);
  for (std::size_t i = 0; i < spec_.tones_hz.size(); ++i) {
    check_tone("tones_hz[" + std::to_string(i) + "]", spec_.tones_hz[i], spec_.ts_s);
  }
  if (!spec_.phases_rad.empty() && spec_.phases_rad.size() != spec_.tones_hz.size()) {
    fail("phases_rad (count)", "0 or the number of tones (" + std::to_string(spec_.tones_hz.size()) + ")",
         static_cast<double>(spec_.phases_rad.size()));
  }
  for (std::size_t i = 0; i < spec_.phases_rad.size(); ++i) {
    if (!std::isfinite(spec_.phases_rad[i])) {
      fail("phases_rad[" + std::to_string(i) + "]", "finite", spec_.phases_rad[i]);
    }
  }
  check_amplitude(spec_.amplitude);
  const double peak = spec_.amplitude * static_cast<double>(spec_.tones_hz.size());
  check_peak("amplitude * tones (peak bound)", peak, bounds);
  init(spec_.ts_s, samples_for(spec_.duration_s, spec_.ts_s, bounds), peak);
}

double MultiSine::value(std::int64_t k) const noexcept {
  if (!in_range(k)) return 0.0;
  double s = 0.0;
  const double t_s = static_cast<double>(k) * spec_.ts_s;
  for (std::size_t i = 0; i < spec_.tones_hz.size(); ++i) {
    const double phase = spec_.phases_rad.empty() ? 0.0 : spec_.phases_rad[i];
    s += std::sin(2.0 * std::numbers::pi * spec_.tones_hz[i] * t_s + phase);
  }
  return spec_.amplitude * s;
}

// ---- Sinusoid ----
Sinusoid::Sinusoid(SinusoidSpec spec, const ExperimentBounds& bounds) : spec_(spec) {
  check_ts(spec_.ts_s);
  check_tone("frequency_hz", spec_.frequency_hz, spec_.ts_s);
  check_amplitude(spec_.amplitude);
  if (!std::isfinite(spec_.phase_rad)) fail("phase_rad", "finite", spec_.phase_rad);
  if (!std::isfinite(spec_.offset)) fail("offset", "finite", spec_.offset);
  const double peak = std::abs(spec_.offset) + spec_.amplitude;
  check_peak("|offset| + amplitude", peak, bounds);
  init(spec_.ts_s, samples_for(spec_.duration_s, spec_.ts_s, bounds), peak);
}

double Sinusoid::value(std::int64_t k) const noexcept {
  if (!in_range(k)) return 0.0;
  const double t_s = static_cast<double>(k) * spec_.ts_s;
  return spec_.offset +
         spec_.amplitude * std::sin(2.0 * std::numbers::pi * spec_.frequency_hz * t_s + spec_.phase_rad);
}

// ---- SquareWave ----
SquareWave::SquareWave(SquareWaveSpec spec, const ExperimentBounds& bounds) : spec_(spec) {
  check_ts(spec_.ts_s);
  check_amplitude(spec_.amplitude);
  if (!std::isfinite(spec_.offset)) fail("offset", "finite", spec_.offset);
  if (!std::isfinite(spec_.period_s) || spec_.period_s <= 0.0) {
    fail("period_s", "finite and > 0", spec_.period_s);
  }
  period_samples_ = static_cast<std::int64_t>(std::llround(spec_.period_s / spec_.ts_s));
  if (period_samples_ < 2 || period_samples_ % 2 != 0) {
    fail("period_s", "an even number >= 2 of samples ts_s = " + num(spec_.ts_s), spec_.period_s);
  }
  const double peak = std::abs(spec_.offset) + spec_.amplitude;
  check_peak("|offset| + amplitude", peak, bounds);
  init(spec_.ts_s, samples_for(spec_.duration_s, spec_.ts_s, bounds), peak);
}

double SquareWave::value(std::int64_t k) const noexcept {
  if (!in_range(k)) return 0.0;
  const bool high = (k % period_samples_) < period_samples_ / 2;
  return spec_.offset + (high ? spec_.amplitude : -spec_.amplitude);
}

// ---- Prbs ----
Prbs::Prbs(PrbsSpec spec, const ExperimentBounds& bounds) : spec_(spec) {
  check_ts(spec_.ts_s);
  check_amplitude(spec_.amplitude);
  check_peak("amplitude", spec_.amplitude, bounds);
  if (spec_.order < 2 || spec_.order > 20) fail("order", "in [2, 20]", spec_.order);
  const std::uint32_t full = (1U << spec_.order) - 1U;
  if (spec_.seed < 1 || spec_.seed > full) {
    fail("seed", "in [1, " + std::to_string(full) + "] (nonzero, order bits)", spec_.seed);
  }
  if (spec_.hold_samples < 1) fail("hold_samples", ">= 1", static_cast<double>(spec_.hold_samples));
  const std::int64_t n = samples_for(spec_.duration_s, spec_.ts_s, bounds);

  const int order = spec_.order;
  std::uint32_t mask = 1U;  // bit 0 always feeds back (the x^order term)
  for (int t : taps_for(order)) mask |= 1U << (order - t);
  bits_.resize(full);
  std::uint32_t s = spec_.seed;
  for (std::uint32_t j = 0; j < full; ++j) {
    bits_[j] = static_cast<std::uint8_t>(s & 1U);
    const auto f = static_cast<std::uint32_t>(std::popcount(s & mask) & 1);
    s = (s >> 1) | (f << (order - 1));
  }
  init(spec_.ts_s, n, spec_.amplitude);
}

bool Prbs::bit(std::int64_t j) const noexcept {
  const auto p = static_cast<std::int64_t>(bits_.size());
  return bits_[static_cast<std::size_t>(((j % p) + p) % p)] != 0;
}

double Prbs::value(std::int64_t k) const noexcept {
  if (!in_range(k)) return 0.0;
  return bit(k / spec_.hold_samples) ? spec_.amplitude : -spec_.amplitude;
}

// ---- StepSequence ----
StepSequence::StepSequence(StepSequenceSpec spec, const ExperimentBounds& bounds) {
  check_ts(spec.ts_s);
  if (spec.levels.empty()) fail("levels (count)", ">= 1", 0.0);
  if (spec.durations_s.size() != spec.levels.size()) {
    fail("durations_s (count)", "equal to the number of levels (" + std::to_string(spec.levels.size()) + ")",
         static_cast<double>(spec.durations_s.size()));
  }
  double peak = 0.0;
  std::int64_t end = 0;
  for (std::size_t i = 0; i < spec.levels.size(); ++i) {
    const std::string idx = "[" + std::to_string(i) + "]";
    if (!std::isfinite(spec.levels[i])) fail("levels" + idx, "finite", spec.levels[i]);
    const double d = spec.durations_s[i];
    const auto w = std::isfinite(d) ? static_cast<std::int64_t>(std::llround(d / spec.ts_s)) : 0;
    if (w < 1) fail("durations_s" + idx, "finite and at least one sample ts_s = " + num(spec.ts_s), d);
    peak = std::max(peak, std::abs(spec.levels[i]));
    end += w;
    ends_.push_back(end);
  }
  check_peak("max |levels|", peak, bounds);
  check_total_duration(end, spec.ts_s, bounds);
  levels_ = std::move(spec.levels);
  init(spec.ts_s, end, peak);
}

double StepSequence::value(std::int64_t k) const noexcept {
  if (!in_range(k)) return 0.0;
  return levels_[static_cast<std::size_t>(segment_of(ends_, k))];
}

// ---- PulseTrain ----
PulseTrain::PulseTrain(PulseTrainSpec spec, const ExperimentBounds& bounds) {
  check_ts(spec.ts_s);
  check_amplitude(spec.amplitude);
  check_peak("amplitude", spec.amplitude, bounds);
  if (!std::isfinite(spec.time_scale) || spec.time_scale <= 0.0) {
    fail("time_scale", "finite and > 0", spec.time_scale);
  }
  if (spec.widths_s.empty()) fail("widths_s (count)", ">= 1", 0.0);
  std::int64_t end = 0;
  for (std::size_t i = 0; i < spec.widths_s.size(); ++i) {
    const double w_s = spec.widths_s[i] * spec.time_scale;
    const auto w = std::isfinite(w_s) ? static_cast<std::int64_t>(std::llround(w_s / spec.ts_s)) : 0;
    if (w < 1) {
      fail("widths_s[" + std::to_string(i) + "]",
           "finite and at least one sample ts_s/time_scale = " + num(spec.ts_s / spec.time_scale),
           spec.widths_s[i]);
    }
    const double sign = (spec.alternate_sign && i % 2 == 1) ? -1.0 : 1.0;
    levels_.push_back(sign * spec.amplitude);
    ends_.push_back(end += w);
    levels_.push_back(0.0);
    ends_.push_back(end += w);
  }
  check_total_duration(end, spec.ts_s, bounds);
  init(spec.ts_s, end, spec.amplitude);
}

double PulseTrain::value(std::int64_t k) const noexcept {
  if (!in_range(k)) return 0.0;
  return levels_[static_cast<std::size_t>(segment_of(ends_, k))];
}

PulseTrainSpec quad_pulse_train_spec(double amplitude, double ts_s) {
  PulseTrainSpec s;
  s.amplitude = amplitude;
  s.widths_s = quad_pulse_widths_s();
  s.ts_s = ts_s;
  s.time_scale = 1.0;
  return s;
}

PulseTrainSpec quad_pulse_train_x5_spec(double amplitude, double ts_s) {
  PulseTrainSpec s = quad_pulse_train_spec(amplitude, ts_s);
  s.time_scale = 5.0;
  return s;
}

}  // namespace sintonia::controller
