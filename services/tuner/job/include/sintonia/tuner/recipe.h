#pragma once
// Recipes: the theses' methodologies as data. A recipe is a list of steps; each says which loop
// is tuned or validated, on which loop the experiment runs and with which design, and which
// method, reference model and prefilter solve it. make_recipe() is also the request's
// feasibility check: it throws std::invalid_argument naming the field.
#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include "sintonia/signal/transfer_function.h"
#include "sintonia/tuner/job_types.h"
#include "sintonia/vrft/vrft.h"
#include "sintonia/wire/types.h"

namespace sintonia::tuner {

enum class StepKind {
  kTune,      // experiment -> dataset -> gate -> solve -> verify -> apply per policy
  kValidate,  // experiment -> dataset -> measured J_MR (and envelope): no gain change
};

struct RecipeStep {
  std::string name;
  StepKind kind = StepKind::kTune;
  std::size_t loop_index = 0;          // request.loop_ids[loop_index]: the loop tuned / measured
  std::size_t excite_loop_index = 0;   // the loop whose reference or input the experiment drives
  wire::ExperimentDesign experiment;
  /// The guarded trial after a commit (APPLY_GUARDED_TRIAL): always a closed-loop design (the
  /// step's own one when it is closed loop, else reference steps of the same amplitude).
  wire::ExperimentDesign guard_experiment;
  wire::TuningMethod method = wire::TuningMethod::METHOD_VRFT;
  /// Td (METHOD_FLEXIBLE_VRFT: the shape, Td = k * td).
  signal::TransferFunction td;
  vrft::Prefilter prefilter;
  /// kValidate: measure against the Td of this earlier step (its flexible k applied).
  std::size_t validates_step = std::numeric_limits<std::size_t>::max();
  /// kValidate on the UPS: check the RMS envelopes (IEC 62040-3, IEEE 944) of the measurement.
  bool envelope = false;
  double nominal_rms = 127.0;
  double load_step_s = 0.03;
  std::size_t rms_window = 360;
  /// Orders searched by the independent ARX verification.
  std::size_t verify_max_order = 6;
  DataQualityOptions quality;
};

struct Recipe {
  std::string name;
  std::vector<RecipeStep> steps;
};

/// The reference model a request names, for a loop of sampling period ts_s:
///   REF_EXPLICIT       model (finite, proper, stable, nonzero, relative degree >= 1)
///   REF_QUAD_RATE      params t_m_s [, overshoot (5)]  -> (1-a1)^2/(z-a1)^2 (flexible shape)
///   REF_QUAD_ANGLE     params t_m_s                    -> (1-a2)^2/(z-a2)^2
///   REF_QUAD_VELOCITY  params t_m_s [, overshoot]      -> T3d (eq. 12)
///   REF_UPS_RESONANT   params p0 [, f0_hz (60)]        -> k z (z-z0)^2/(z-p0)^4, fs = 1/ts_s
///   REF_SECOND_ORDER   params settling_time_s (>= 4 ts_s), overshoot [0, 1)
/// Throws std::invalid_argument naming "reference_model.<field>" and the range.
signal::TransferFunction reference_model_from_spec(const wire::ReferenceModelSpec& spec, double ts_s);

/// The prefilter a request names (FILTER_USER: user_filter, finite, proper, stable).
vrft::Prefilter prefilter_from_request(wire::FilterKind kind, const wire::TransferFunction& user);

/// Builds the recipe named by request.recipe for the loops given (loops[i] is request.loop_ids[i]):
///   "generic"            one loop (any class; the request's method, model, filter, experiment);
///   "quadcopter_cascade" loops {rate (P), angle (P), velocity (PI)}, inner first; params t_m_s;
///                        1 rate by flexible VRFT, 2 angle by flexible VRFT (both on angle pulse-train
///                        trials), 3 validation trial, 4 velocity by VRFT (PI, request.filter) from a
///                        closed-loop x5 pulse-train trial; Td from T_m and T (vrft designers);
///   "ups"                loops {current (feedback gain), voltage (resonant)}; params p0, c_f_f, y0_s;
///                        1 open-loop multisine, 2 K_iL by feedback-path VRFT, 3 second trial with the
///                        current loop closed, 4 resonant VRFT, 5 load-step validation (envelopes);
///   "lpv"                one loop of class CTRL_LPV_PID, METHOD_LPV_VRFT, scheduled on the loop's
///                        schedule signal (CSTR: its output; LPV plant: p).
/// Throws std::invalid_argument naming the field: "recipe" (unknown), "loop_ids" (count),
/// "controller_class" (the loop hosts another class), "method", "reference_model...".
Recipe make_recipe(const wire::TuningRequest& request, const std::vector<const LoopConfig*>& loops);

/// True for the excitations that drive a loop's reference (pulse trains, sine, reference steps).
bool is_closed_loop(wire::ExcitationKind k);
/// d itself when closed loop; else EXC_REF_STEPS with d's amplitude, offset, duration and period
/// (period_s 0 -> duration_s / 4).
wire::ExperimentDesign guard_design(const wire::ExperimentDesign& d);

/// wire::ControllerClass <-> controller::Structure.
controller::Structure structure_of(wire::ControllerClass c);

}  // namespace sintonia::tuner
