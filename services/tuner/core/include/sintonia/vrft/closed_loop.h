#pragma once
// Closed-loop simulation of (cascaded) controllers around a plantsim plant, and J_MR.
//
// Loops are listed OUTERMOST FIRST. At sample k every loop reads its measured plant output y_i(k);
// loop 0 gets the reference r(k), loop i > 0 gets the output of loop i-1 as its reference;
// the innermost loop's output drives plant input `plant_input`; then the plant advances one
// sample (zero-order hold). Other plant inputs follow `exogenous_inputs` (0 if absent).
#include <cstddef>
#include <map>
#include <optional>
#include <vector>

#include "sintonia/control/controller.h"
#include "sintonia/plantsim/plant.h"
#include "sintonia/signal/transfer_function.h"

namespace sintonia::vrft {

struct Loop {
  control::Controller* controller = nullptr;  // not owned; stepped with e = r - y (or y for FeedbackGain)
  std::size_t measured_output = 0;             // index into plant.outputs()
  /// Scheduling variable for LPV controllers: a plant output index...
  std::optional<std::size_t> schedule_output;
  /// ...or a given signal (length >= reference length).
  std::vector<double> schedule_signal;
  /// true: the controller is in the feedback path, u = r - C y (FeedbackGain).
  bool feedback_path = false;
};

struct LoopTrace {
  std::vector<double> r, y, u, p;  // reference, measurement, loop output, schedule (if any)
};

struct ClosedLoopResult {
  std::vector<LoopTrace> loops;          // same order as the loops given
  std::vector<std::vector<double>> plant_outputs;  // [k][j]
  std::size_t schedule_out_of_range = 0; // LPV steps with p outside the design range
  bool diverged = false;                  // a signal became non-finite or exceeded divergence_limit
};

struct SimulationOptions {
  std::size_t plant_input = 0;
  std::map<std::size_t, std::vector<double>> exogenous_inputs;
  /// Operating point added to the innermost loop output before it reaches the plant (e.g. the
  /// equilibrium input of a nonlinear plant; the controllers work in deviations from it).
  double input_offset = 0.0;
  double divergence_limit = 1e12;
  bool reset_plant = true;
  bool reset_controllers = true;
};

/// Runs reference.size() samples. Throws std::invalid_argument naming "loops" (empty, null
/// controller), "measured_output"/"schedule_output" (out of range), "schedule_signal" (too short),
/// "plant_input" or "exogenous_inputs" (index/length).
ClosedLoopResult simulate_closed_loop(plantsim::Plant& plant, const std::vector<Loop>& loops,
                                      const std::vector<double>& reference, const SimulationOptions& opt = {});

/// Open-loop run: inputs[i] drives plant input i (all the same length N, one per plant input).
/// Returns outputs[j][k], j = plant output, k = 0..N-1 (y(k) is read before advancing with u(k)).
/// Throws std::invalid_argument naming "inputs" on a count or length mismatch.
std::vector<std::vector<double>> simulate_open_loop(plantsim::Plant& plant,
                                                    const std::vector<std::vector<double>>& inputs,
                                                    bool reset_plant = true);

/// J_MR = mean[(y(t) - (Td r)(t))^2] over t = skip .. N-1 (Td r from rest).
/// Throws std::invalid_argument on a length mismatch ("y") or an improper td.
double j_mr(const signal::TransferFunction& td, const std::vector<double>& r, const std::vector<double>& y,
            std::size_t skip = 0);

/// A train of rectangular pulses (the quadcopter thesis's standard reference, Fig. 7 style): for
/// each width w in widths_s, +amplitude for w seconds, 0 for w seconds, -amplitude for w seconds,
/// 0 for w seconds. Throws std::invalid_argument naming "ts_s" or "widths_s".
std::vector<double> pulse_train(const std::vector<double>& widths_s, double amplitude, double ts_s);

}  // namespace sintonia::vrft
