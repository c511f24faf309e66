#pragma once
// From an operator's experiment design (the fields of the wire's ExperimentDesign, as core
// types) to a validated ExperimentPlan for one loop.

#include <cstdint>
#include <string>
#include <vector>

#include "sintonia/controller/loop_core.h"
#include "sintonia/controller/loop_spec.h"

namespace sintonia::controller {

enum class ExcitationKind : std::uint8_t {
  kMultiSine,     // open loop: u = amplitude·Σ sin(2π f_i t), f_i = tones_hz
  kSquare,        // open loop: offset ± amplitude, period period_s
  kPrbs,          // open loop: offset ± amplitude, each bit held period_s (≥ one sample)
  kSteps,         // open loop: offset + amplitude·(+1, −1, +1, ...) or ·levels[i], each held period_s
  kPulseTrain,    // closed loop: thesis 000 pulse train (default widths), amplitude, offset
  kPulseTrainX5,  // closed loop: the same with pulses five times longer
  kSine,          // closed loop: r = offset + amplitude·sin(2π t / period_s), after one period
                  // of normal running, from the step at which the running reference rises
                  // through offset (at most one more period; ExperimentPlan::settle_steps, start_wait_max)
  kRefSteps       // closed loop: like kSteps on the reference
};

struct ExperimentDesign {
  ExcitationKind excitation = ExcitationKind::kMultiSine;
  double amplitude = 0.0;
  double offset = 0.0;            // kMultiSine ignores it only if 0 (else rejected)
  double duration_s = 0.0;        // > 0; for pulse trains 0 means "the train's own length"
  double period_s = 0.0;          // kSquare, kPrbs, kSteps, kRefSteps, kSine
  std::vector<double> tones_hz;   // kMultiSine
  std::uint32_t seed = 1;         // kPrbs (LFSR seed, ≥ 1)
  double output_limit = 0.0;      // abort when |y| > output_limit; 0 = no envelope
  double max_saturation_s = 0.0;  // abort after this long continuously saturated; 0 = no limit
  // Load step (UPS load test): over experiment samples [round(at/ts), round((at + duration)/ts)),
  // the loop asks for the load admittance_s (LoopStep::load_admittance_s). 0 = none;
  // else at_s >= 0, duration_s > 0 and the step must end within the experiment.
  double load_step_at_s = 0.0;
  double load_step_duration_s = 0.0;
  double load_step_admittance_s = 0.0;
  // The loop runs as it is for round(settle_s/ts) samples before the first experiment sample
  // (>= 0, at most bounds.max_duration_s; a sine settles at least one period).
  double settle_s = 0.0;
  // kSteps, kRefSteps: offset + amplitude·levels[i], each held period_s, in order; duration_s 0
  // runs the whole sequence, else cuts it (duration_s <= levels × period_s). Empty: alternating ±1.
  std::vector<double> levels;
};

// Builds the generator and the abort limits. The amplitude bound is `bounds.max_amplitude`
// (the loop's safety limit on the signal) and the duration bound `bounds.max_duration_s`.
// PRBS: order = the smallest n in [2, 20] with (2^n − 1)·hold ≥ the experiment's samples.
// Throws std::invalid_argument naming the field (of the design or of the generator spec) and the
// allowed range.
ExperimentPlan make_experiment_plan(const std::string& experiment_id, const ExperimentDesign& design,
                                    const LoopSpec& loop, const ExperimentBounds& bounds);

}  // namespace sintonia::controller
