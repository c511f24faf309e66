#pragma once
// Excitation (open-loop) and reference-profile (closed-loop) generators, evaluated at the sample
// index k. No clocks: the caller owns time, and k = 0 is the first sample of the experiment.
//
// Every generator is validated up front by its constructor against ExperimentBounds; a bad field
// throws std::invalid_argument whose message names the field and the allowed range. After
// construction, value(k) neither allocates nor throws.

#include <cstdint>
#include <memory>
#include <vector>

namespace sintonia::controller {

// Safety bounds every experiment must respect (set per loop by the operator).
struct ExperimentBounds {
  double max_amplitude = 1.0;     // bound on the peak |value(k)| the generator can ever produce
  double max_duration_s = 60.0;   // bound on the generator's duration
};

// A signal defined on k = 0 .. length() − 1. Outside that range value(k) returns 0.
class Generator {
 public:
  virtual ~Generator() = default;
  // The signal at sample k. Never throws, never allocates.
  virtual double value(std::int64_t k) const noexcept = 0;
  // Number of samples of the experiment (≥ 1).
  std::int64_t length() const noexcept { return length_; }
  // The sampling period the generator was built for [s].
  double ts_s() const noexcept { return ts_s_; }
  // An upper bound of |value(k)| over all k (what the amplitude bound was checked against).
  double peak_bound() const noexcept { return peak_bound_; }

 protected:
  Generator() = default;
  // Called once by each constructor after validation.
  void init(double ts_s, std::int64_t length, double peak_bound) noexcept {
    ts_s_ = ts_s;
    length_ = length;
    peak_bound_ = peak_bound;
  }
  bool in_range(std::int64_t k) const noexcept { return k >= 0 && k < length_; }

 private:
  double ts_s_ = 0.0;
  std::int64_t length_ = 0;
  double peak_bound_ = 0.0;
};

// Multi-sine: value(k) = amplitude · Σ_i sin(2π f_i k ts_s + φ_i).
// amplitude is per tone (the UPS trial is amplitude 10 on six tones); the bound checked is the
// worst case amplitude · n_tones ≤ max_amplitude.
struct MultiSineSpec {
  std::vector<double> tones_hz;    // each in (0, 1/(2 ts_s)), non-empty
  double amplitude = 0.0;          // > 0
  double ts_s = 0.0;               // > 0
  double duration_s = 0.0;         // in (0, max_duration_s]; length = round(duration_s / ts_s)
  std::vector<double> phases_rad;  // empty (all 0) or one per tone
};
class MultiSine final : public Generator {
 public:
  MultiSine(MultiSineSpec spec, const ExperimentBounds& bounds);
  double value(std::int64_t k) const noexcept override;

 private:
  MultiSineSpec spec_;
};

// Single sinusoid: value(k) = offset + amplitude · sin(2π f k ts_s + phase_rad).
// Bound checked: |offset| + amplitude ≤ max_amplitude.
struct SinusoidSpec {
  double amplitude = 0.0;     // > 0
  double frequency_hz = 0.0;  // in (0, 1/(2 ts_s))
  double ts_s = 0.0;          // > 0
  double duration_s = 0.0;    // in (0, max_duration_s]
  double phase_rad = 0.0;
  double offset = 0.0;
};
class Sinusoid final : public Generator {
 public:
  Sinusoid(SinusoidSpec spec, const ExperimentBounds& bounds);
  double value(std::int64_t k) const noexcept override;

 private:
  SinusoidSpec spec_;
};

// Square wave of period P = round(period_s / ts_s) samples (P even, ≥ 2):
//   value(k) = offset + amplitude for (k mod P) < P/2, offset − amplitude otherwise.
// Bound checked: |offset| + amplitude ≤ max_amplitude.
struct SquareWaveSpec {
  double amplitude = 0.0;   // > 0
  double period_s = 0.0;    // round(period_s/ts_s) must be an even number ≥ 2
  double ts_s = 0.0;        // > 0
  double duration_s = 0.0;  // in (0, max_duration_s]
  double offset = 0.0;
};
class SquareWave final : public Generator {
 public:
  SquareWave(SquareWaveSpec spec, const ExperimentBounds& bounds);
  double value(std::int64_t k) const noexcept override;

 private:
  SquareWaveSpec spec_;
  std::int64_t period_samples_;
};

// Pseudo-random binary sequence from a maximal-length Fibonacci LFSR of `order` bits.
//   state s (order bits, s₀ = seed ≠ 0); the output bit of draw j is b_j = s_j & 1;
//   feedback f = XOR of the state bits at positions {0} ∪ {order − t : t a tap of the primitive
//   polynomial x^order + Σ x^t + 1}; s_{j+1} = (s_j >> 1) | (f << (order − 1)).
//   value(k) = +amplitude if b_{⌊k/hold_samples⌋ mod (2^order − 1)} = 1, else −amplitude.
// The period is 2^order − 1 draws (tested for every order). Polynomials: Xilinx XAPP052 table.
struct PrbsSpec {
  double amplitude = 0.0;         // > 0, ≤ max_amplitude
  int order = 0;                  // in [2, 20]
  std::uint32_t seed = 1;         // in [1, 2^order − 1]
  std::int64_t hold_samples = 1;  // ≥ 1: each bit is held this many samples
  double ts_s = 0.0;              // > 0
  double duration_s = 0.0;        // in (0, max_duration_s]
};
class Prbs final : public Generator {
 public:
  Prbs(PrbsSpec spec, const ExperimentBounds& bounds);
  double value(std::int64_t k) const noexcept override;
  // The bit b_j of draw j (j ≥ 0), for tests and the recorder.
  bool bit(std::int64_t j) const noexcept;
  std::int64_t period_draws() const noexcept { return static_cast<std::int64_t>(bits_.size()); }

 private:
  PrbsSpec spec_;
  std::vector<std::uint8_t> bits_;  // one full period, computed at construction
};

// Step sequence: level i is held for round(durations_s[i] / ts_s) ≥ 1 samples, in order.
// length = Σ of those sample counts. Bound checked: max |level| ≤ max_amplitude.
struct StepSequenceSpec {
  std::vector<double> levels;       // non-empty, finite
  std::vector<double> durations_s;  // one per level, each with round(d/ts_s) ≥ 1
  double ts_s = 0.0;                // > 0
};
class StepSequence final : public Generator {
 public:
  StepSequence(StepSequenceSpec spec, const ExperimentBounds& bounds);
  double value(std::int64_t k) const noexcept override;

 private:
  std::vector<double> levels_;
  std::vector<std::int64_t> ends_;  // exclusive end sample of each level
};

// The quadcopter thesis's standard reference (thesis 000 §3.3, Fig. 7): a succession of
// rectangular pulses of different widths. For each width w_i (times time_scale): the signal is
// ±amplitude for W_i = round(w_i·time_scale/ts_s) samples, then 0 for W_i samples. With
// alternate_sign the i-th pulse has sign (−1)^i, otherwise all are positive.
// length = Σ 2·W_i. time_scale = 5 gives the "pulses five times longer" of the velocity trial.
// Bound checked: amplitude ≤ max_amplitude.
struct PulseTrainSpec {
  double amplitude = 0.0;       // > 0
  std::vector<double> widths_s; // non-empty, each with round(w·time_scale/ts_s) ≥ 1
  double ts_s = 0.0;            // > 0
  double time_scale = 1.0;      // > 0
  bool alternate_sign = true;
};
// The thesis text gives no numeric widths (Fig. 7 is an image absent from the text); these
// defaults are this project's choice, spanning the roll-angle loop's closed-loop time constant
// (≈ 0.1 s at T = 4.1 ms) up to a few seconds. Override them per experiment.
inline const std::vector<double>& quad_pulse_widths_s() {
  static const std::vector<double> kWidths = {2.0, 1.0, 0.5, 0.25};
  return kWidths;
}
class PulseTrain final : public Generator {
 public:
  PulseTrain(PulseTrainSpec spec, const ExperimentBounds& bounds);
  double value(std::int64_t k) const noexcept override;

 private:
  std::vector<double> levels_;      // pulse level per segment (pulse, rest, pulse, rest, ...)
  std::vector<std::int64_t> ends_;
};

// The standard pulse train (time_scale 1) and its ×5 version, with the default widths.
PulseTrainSpec quad_pulse_train_spec(double amplitude, double ts_s);
PulseTrainSpec quad_pulse_train_x5_spec(double amplitude, double ts_s);

}  // namespace sintonia::controller
