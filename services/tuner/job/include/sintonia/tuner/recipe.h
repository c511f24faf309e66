#pragma once
// Recipes: the theses' methodologies as data. A recipe is a list of steps; each says which loop
// is tuned or validated, on which loop the experiment runs and with which design, and which
// method, reference model and prefilter solve it. make_recipe() is also the request's
// feasibility check: it throws std::invalid_argument naming the field.
#include <cstddef>
#include <limits>
#include <optional>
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
  /// request's trial if it names one, else the step's own one when it is closed loop, else reference
  /// steps of the same amplitude).
  wire::ExperimentDesign guard_experiment;
  wire::TuningMethod method = wire::TuningMethod::METHOD_STANDARD;
  /// Td (METHOD_FLEXIBLE: the shape, Td = k * td).
  signal::TransferFunction td;
  vrft::Prefilter prefilter;
  /// kValidate: measure against the Td of this earlier step (its flexible k applied).
  std::size_t validates_step = std::numeric_limits<std::size_t>::max();
  /// APPLY_GUARDED_TRIAL: false commits without a trial of its own, for a step whose gains a
  /// later step's guarded trial (and the recipe's validation) judge together with its own.
  bool guarded = true;
  /// The loop the guarded trial runs on and is judged by (default: the step's own loops, as
  /// above), with the Td its J_MR is measured against. The UPS judges a new K_iL by the voltage
  /// loop it serves. The monitor's baseline is then the tracking error of the job's last
  /// validation trial on that loop (the same design), if any.
  std::optional<std::size_t> guard_loop_index;
  signal::TransferFunction guard_td;
  /// > 0: the guarded trial's GuardOptions::error_floor (squared units of the measurement) for
  /// this step, in place of the engine's.
  double guard_error_floor = 0.0;
  /// kValidate on the UPS: check the RMS envelopes (IEC 62040-3, IEEE 944) of the measurement
  /// after each load step (experiment.load_step_at_s, and its end, the step back).
  bool envelope = false;
  double nominal_rms = 127.0;
  std::size_t rms_window = 360;
  /// kValidate: the loop whose control is the plant's input (the UPS bridge voltage); its dataset
  /// over the same trial is judged against that loop's limits (u_min, u_max): any sample at a
  /// limit fails the validation ("DC bus saturation").
  std::optional<std::size_t> bus_loop_index;
  /// kTune, linear controllers: refuse a candidate with a zero outside the open unit disc or with
  /// a real part <= 0 (the UPS thesis's acceptance of a resonant design).
  bool zeros_in_right_half_disc = false;
  /// kTune: the solver drops the regression rows of the trial's first skip_initial_s seconds
  /// (vrft::Options::skip_initial_rows). A live loop's trial starts from the state the running
  /// loop left, not from rest as VRFT's filters assume; that free response decays within the
  /// plant's and the filters' time constants, and only the rows after it are the response to u.
  double skip_initial_s = 0.0;
  /// Orders searched by the independent ARX verification.
  std::size_t verify_max_order = 6;
  DataQualityOptions quality;
};

struct Recipe {
  std::string name;
  std::vector<RecipeStep> steps;
};

/// The request's first field beyond the bounds of sintonia/vrft/limits.h, as "<field>: <value>
/// <unit>, at most <cap>" ("reference_model.model.den: 5003 coefficients, at most 64"), or "" when
/// every field is within them. It reads sizes and scalars only (and job_id's characters, after its
/// length), so it is cheap whatever the request holds; run it before anything else reads one.
/// Checked: job_id (1 to kMaxJobIdLength characters from [A-Za-z0-9._-], the first a letter or
/// a digit), loop_ids (count), reference_model.model and user_filter (coefficients of num and den),
/// reference_model.params (count; delay_samples an integer in [0, kMaxDesignerDelaySamples]),
/// experiment and trial (times, tones_hz, levels, levels x period_s), experiment_timeout_s and
/// job_timeout_s. make_recipe() throws it as std::invalid_argument.
std::string request_bounds_problem(const wire::TuningRequest& request);

/// The reference model a request names, for a loop of sampling period ts_s:
///   REF_EXPLICIT             model (finite, proper, stable, nonzero, relative degree >= 1)
///   REF_QUADCOPTER_RATE      params t_m_s [, overshoot (5)]  -> (1-a1)^2/(z-a1)^2 (flexible shape)
///   REF_QUADCOPTER_ANGLE     params t_m_s                    -> (1-a2)^2/(z-a2)^2
///   REF_QUADCOPTER_VELOCITY  params t_m_s [, overshoot]      -> T3d (eq. 12)
///   REF_UPS                  params p0 [, f0_hz (60)]        -> k z (z-z0)^2/(z-p0)^4, fs = 1/ts_s
///   REF_SECOND_ORDER         params settling_time_s (>= 4 ts_s), overshoot [0, 1) [, delay_samples (0)]
/// t_m_s and settling_time_s are at most vrft::kMaxModelHorizonSamples ts_s, delay_samples an
/// integer in [0, vrft::kMaxDesignerDelaySamples].
/// Throws std::invalid_argument naming "reference_model.<field>" and the range.
signal::TransferFunction reference_model_from_spec(const wire::ReferenceModelSpec& spec, double ts_s);

/// The prefilter a request names (FILTER_USER: user_filter, finite, proper, stable; FILTER_SPECTRAL:
/// spectral_ar_order in [1, vrft::kMaxSpectralArOrder], 0 for the default 8).
vrft::Prefilter prefilter_from_request(const wire::TuningRequest& request);

/// Builds the recipe named by request.recipe for the loops given (loops[i] is request.loop_ids[i]):
///   "generic"            one loop (any class; the request's method, model, filter, experiment);
///   "quadcopter_cascade" loops {rate (P), angle (P), velocity (PI)}, inner first; params t_m_s;
///                        1 rate by flexible VRFT, 2 angle by flexible VRFT (both on angle pulse-train
///                        trials), 3 validation trial, 4 velocity by VRFT (PI, request.filter) from a
///                        closed-loop x5 pulse-train trial; Td from T_m and T (vrft designers);
///   "ups"                loops {current (feedback gain), voltage (resonant)}; params p0 [, f0_hz (60),
///                        c_f_f (300e-6), load_admittance_s (0.2), y0_s (= load_admittance_s)]; 0
///                        baseline trial of the voltage loop (sine, the guards' baseline and J_MR
///                        before), 1 open-loop multisine, loaded, 2 K_iL by feedback-path VRFT against
///                        the thesis's printed T_diL with Y0 = y0_s (judged by steps 4-5), 3 second
///                        trial with the current loop closed, loaded, 4 resonant VRFT (zeros in the
///                        right half of the unit disc; both trials solved without their first
///                        0.1 s), 5 load-step validation: 0 -> load_admittance_s at 0.5 s and
///                        back 2.2 s later, both RMS envelopes after each step, no
///                        sample of the bridge voltage at the bus limits;
///   "lpv"                one loop of class CTRL_LPV_PID, METHOD_LPV, scheduled on the loop's
///                        schedule signal (CSTR: its output; LPV plant: p).
/// First request_bounds_problem(request), then the recipe; each step's experiment and trial must
/// hold at most vrft::kMaxLiveDatasetSamples samples at the ts_s of the loop the step measures.
/// Throws std::invalid_argument naming the field: "recipe" (unknown), "trial" (given to a recipe with
/// its own trials), "trial.excitation" (open loop), "loop_ids" (count),
/// "controller_class" (the loop hosts another class), "method", "reference_model...".
Recipe make_recipe(const wire::TuningRequest& request, const std::vector<const LoopConfig*>& loops);

/// The request names its own guarded trial (request.trial.amplitude != 0): the generic and lpv
/// recipes run it instead of guard_design(experiment); the others refuse it ("trial").
bool has_trial(const wire::TuningRequest& request);
/// That trial, with the experiment's output_limit, max_saturation_s and settle_s wherever the
/// trial leaves them 0.
wire::ExperimentDesign own_trial(const wire::TuningRequest& request);

/// True for the excitations that drive a loop's reference (pulse trains, sine, reference steps).
bool is_closed_loop(wire::ExcitationKind k);
/// d itself when closed loop; else EXC_REF_STEPS with d's amplitude, offset, duration and period
/// (period_s 0 -> duration_s / 4), without d's levels.
wire::ExperimentDesign guard_design(const wire::ExperimentDesign& d);

}  // namespace sintonia::tuner
