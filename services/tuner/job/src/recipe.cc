#include "sintonia/tuner/recipe.h"

#include <cctype>
#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "sintonia/text/text.h"
#include "sintonia/vrft/limits.h"
#include "sintonia/vrft/reference_kind.h"
#include "sintonia/vrft/reference_models.h"

namespace sintonia::tuner {
namespace {

using signal::TransferFunction;
using wire::ControllerClass;
using wire::TuningMethod;

template <class E>
std::string enum_name(E e) {
  const auto i = static_cast<std::size_t>(e);
  const auto& names = wire::EnumInfo<E>::kNames;
  return i < names.size() ? std::string(names[i]) : "#" + std::to_string(i);
}

// Numbers in messages as an ostream prints them (6 significant digits).
std::string num(double v) { return text::num(v, 6); }

const wire::NamedValue* find_param(const wire::ReferenceModelSpec& spec, const std::string& name) {
  for (const auto& p : spec.params)
    if (p.name == name) return &p;
  return nullptr;
}

double param(const wire::ReferenceModelSpec& spec, const std::string& name, std::optional<double> def = {}) {
  const auto* p = find_param(spec, name);
  if (p == nullptr) {
    if (def) return *def;
    throw std::invalid_argument("reference_model.params." + name + " is required");
  }
  if (!std::isfinite(p->value))
    throw std::invalid_argument("reference_model.params." + name + " must be finite (got " + num(p->value) + ")");
  return p->value;
}

// "<field>: <got> <unit>, at most <cap>": the message of every bound of limits.h.
std::string over(const std::string& field, double got, const char* unit, double cap) {
  return field + ": " + num(got) + " " + unit + ", at most " + num(cap);
}

// delay_samples is cast to int: an integer in [0, kMaxDesignerDelaySamples] first ("" if so).
std::string delay_problem(double v) {
  if (v >= 0.0 && v <= vrft::kMaxDesignerDelaySamples && v == std::floor(v)) return "";
  return "reference_model.params.delay_samples must be an integer in [0, " +
         std::to_string(vrft::kMaxDesignerDelaySamples) + "] (got " + num(v) + ")";
}

// A designer's time (t_m_s, settling_time_s), at most kMaxModelHorizonSamples samples of ts_s.
double horizon_param(const wire::ReferenceModelSpec& spec, const std::string& name, double ts_s) {
  const double v = param(spec, name);
  if (ts_s > 0.0 && v / ts_s > vrft::kMaxModelHorizonSamples)
    throw std::invalid_argument(over("reference_model.params." + name, v / ts_s, "samples of ts_s",
                                     vrft::kMaxModelHorizonSamples));
  return v;
}

std::string tf_problem(const wire::TransferFunction& w, const std::string& field) {
  if (w.num.size() > vrft::kMaxTfCoefficients)
    return over(field + ".num", static_cast<double>(w.num.size()), "coefficients", vrft::kMaxTfCoefficients);
  if (w.den.size() > vrft::kMaxTfCoefficients)
    return over(field + ".den", static_cast<double>(w.den.size()), "coefficients", vrft::kMaxTfCoefficients);
  return "";
}

bool is_steps(wire::ExcitationKind k) {
  return k == wire::ExcitationKind::EXC_STEPS || k == wire::ExcitationKind::EXC_REF_STEPS;
}

// The time an experiment runs (without settle_s): a steps design without duration_s runs its
// levels, each held period_s.
double run_time_s(const wire::ExperimentDesign& d) {
  return is_steps(d.excitation) && d.duration_s == 0.0 ? static_cast<double>(d.levels.size()) * d.period_s
                                                       : d.duration_s;
}

std::string design_problem(const wire::ExperimentDesign& d, const std::string& prefix) {
  const double cap = vrft::kMaxExcitationDurationS;
  const std::pair<const char*, double> times[] = {
      {"duration_s", d.duration_s},         {"settle_s", d.settle_s},
      {"period_s", d.period_s},             {"load_step_at_s", d.load_step_at_s},
      {"load_step_duration_s", d.load_step_duration_s}, {"max_saturation_s", d.max_saturation_s}};
  for (const auto& [name, v] : times)
    if (v > cap) return over(prefix + "." + name, v, "s", cap);
  if (d.tones_hz.size() > vrft::kMaxExcitationTones)
    return over(prefix + ".tones_hz", static_cast<double>(d.tones_hz.size()), "tones",
                static_cast<double>(vrft::kMaxExcitationTones));
  if (d.levels.size() > vrft::kMaxExcitationLevels)
    return over(prefix + ".levels", static_cast<double>(d.levels.size()), "levels",
                static_cast<double>(vrft::kMaxExcitationLevels));
  if (run_time_s(d) > cap) return over(prefix + ".levels x " + prefix + ".period_s", run_time_s(d), "s", cap);
  return "";
}

TransferFunction checked_tf(const wire::TransferFunction& w, const std::string& field) {
  if (const std::string p = tf_problem(w, field); !p.empty()) throw std::invalid_argument(p);
  if (w.num.empty() || w.den.empty()) throw std::invalid_argument(field + ": num and den must be non-empty");
  for (std::size_t i = 0; i < w.num.size(); ++i)
    if (!std::isfinite(w.num[i])) throw std::invalid_argument(field + ".num[" + std::to_string(i) + "] must be finite");
  for (std::size_t i = 0; i < w.den.size(); ++i)
    if (!std::isfinite(w.den[i])) throw std::invalid_argument(field + ".den[" + std::to_string(i) + "] must be finite");
  return TransferFunction(w.num, w.den);
}

void check_model(const TransferFunction& td, const std::string& field) {
  vrft::validate_reference_model(td, field);
  if (td.relative_degree() < 1)
    throw std::invalid_argument(field + ": relative degree must be >= 1 (got " + std::to_string(td.relative_degree()) +
                                "): a sampled loop cannot respond in the same sample");
}

void expect_class(const LoopConfig& loop, ControllerClass want, const std::string& field) {
  if (loop.descriptor.controller_class != want)
    throw std::invalid_argument(field + ": loop '" + loop.descriptor.loop_id + "' hosts " +
                                enum_name(loop.descriptor.controller_class) + ", the recipe needs " + enum_name(want));
}

RecipeStep base_step(const std::string& name, std::size_t loop, std::size_t excite, const wire::ExperimentDesign& d) {
  RecipeStep s;
  s.name = name;
  s.loop_index = loop;
  s.excite_loop_index = excite;
  s.experiment = d;
  s.guard_experiment = guard_design(d);
  return s;
}

Recipe generic(const wire::TuningRequest& req, const std::vector<const LoopConfig*>& loops, bool lpv) {
  if (loops.size() != 1)
    throw std::invalid_argument("loop_ids: the " + req.recipe + " recipe tunes exactly 1 loop (got " +
                                std::to_string(loops.size()) + ")");
  const LoopConfig& loop = *loops[0];
  if (req.controller_class != loop.descriptor.controller_class)
    throw std::invalid_argument("controller_class: loop '" + loop.descriptor.loop_id + "' hosts " +
                                enum_name(loop.descriptor.controller_class) + ", the request asks for " +
                                enum_name(req.controller_class));
  if (lpv) {
    expect_class(loop, ControllerClass::CTRL_LPV_PID, "controller_class");
    if (req.method != TuningMethod::METHOD_LPV)
      throw std::invalid_argument("method: the lpv recipe uses METHOD_LPV (got " + enum_name(req.method) + ")");
    if (loop.descriptor.schedule_signal.empty())
      throw std::invalid_argument("loop_ids[0]: loop '" + loop.descriptor.loop_id + "' has no schedule_signal");
  }
  switch (req.method) {
    case TuningMethod::METHOD_IV:
      throw std::invalid_argument("method: METHOD_IV needs two trials with the same excitation; no recipe runs it yet");
    case TuningMethod::METHOD_LPV:
      if (loop.descriptor.controller_class != ControllerClass::CTRL_LPV_PID)
        throw std::invalid_argument("method: METHOD_LPV needs a CTRL_LPV_PID loop");
      break;
    case TuningMethod::METHOD_JOINT:
      throw std::invalid_argument("method: METHOD_JOINT needs the voltage and the inductor current of one trial; no "
                                  "recipe runs it yet");
    case TuningMethod::METHOD_FEEDBACK:
      if (loop.descriptor.controller_class != ControllerClass::CTRL_FEEDBACK_GAIN)
        throw std::invalid_argument("method: METHOD_FEEDBACK needs a CTRL_FEEDBACK_GAIN loop");
      if (req.filter == wire::FilterKind::FILTER_TD_ONE_MINUS_TD || req.filter == wire::FilterKind::FILTER_SPECTRAL)
        throw std::invalid_argument("filter: the feedback method needs FILTER_TD_SQUARED, FILTER_TD_SQUARED_NORMALIZED, "
                                    "FILTER_UNITY or FILTER_USER (got " + enum_name(req.filter) + ")");
      break;
    case TuningMethod::METHOD_FLEXIBLE:
      if (req.filter == wire::FilterKind::FILTER_TD_ONE_MINUS_TD || req.filter == wire::FilterKind::FILTER_SPECTRAL)
        throw std::invalid_argument("filter: flexible VRFT needs a filter independent of k (FILTER_TD_SQUARED_NORMALIZED, "
                                    "FILTER_UNITY or FILTER_USER)");
      break;
    default:
      break;
  }
  Recipe r;
  r.name = req.recipe;
  RecipeStep s = base_step(loop.descriptor.loop_id + ": " + enum_name(req.method), 0, 0, req.experiment);
  if (has_trial(req)) s.guard_experiment = own_trial(req);
  s.method = req.method;
  s.td = reference_model_from_spec(req.reference_model, loop.descriptor.ts_s);
  s.prefilter = prefilter_from_request(req);
  r.steps.push_back(std::move(s));
  return r;
}

// The cascade's settle time when the request gives none. The slowest loop a trial follows, the
// thesis's initial angle loop (kp 3), took up to 1.26 s to come within 1 % of a pulse's amplitude
// in the demo's angle trial (trial_2.csv). 3 s was enough while the tuner waited a fixed 0.3 s
// before each dataset (the loops rested meanwhile); without that wait, what was left of the last
// trial still moved the angle gain by up to 3.2e-3 between runs of the same cascade, against
// 7e-4 with 6 s (fleet_cascade_test, 12 cascades each).
constexpr double kCascadeSettleS = 6.0;

Recipe quadcopter(const wire::TuningRequest& req, const std::vector<const LoopConfig*>& loops) {
  if (loops.size() != 3)
    throw std::invalid_argument("loop_ids: quadcopter_cascade needs {rate, angle, velocity}, inner first (got " +
                                std::to_string(loops.size()) + ")");
  expect_class(*loops[0], ControllerClass::CTRL_P, "loop_ids[0]");
  expect_class(*loops[1], ControllerClass::CTRL_P, "loop_ids[1]");
  expect_class(*loops[2], ControllerClass::CTRL_PI, "loop_ids[2]");
  const double ts = loops[0]->descriptor.ts_s;
  const double t_m = horizon_param(req.reference_model, "t_m_s", ts);
  const double os = param(req.reference_model, "overshoot", 5.0);
  const auto m = vrft::quadcopter_reference_models(t_m, ts, os);
  Recipe r;
  r.name = req.recipe;
  wire::ExperimentDesign trial = req.experiment;
  // The trials follow each other (and the commits) within a few samples: each lets the cascade
  // settle first, or a trial that starts inside the last one's transient measures that transient.
  if (trial.settle_s == 0.0) trial.settle_s = kCascadeSettleS;
  trial.excitation = wire::ExcitationKind::EXC_PULSE_TRAIN;
  wire::ExperimentDesign x5 = trial;
  x5.excitation = wire::ExcitationKind::EXC_PULSE_TRAIN_X5;

  RecipeStep s1 = base_step("1 rate loop: flexible VRFT", 0, 1, trial);
  s1.method = TuningMethod::METHOD_FLEXIBLE;
  s1.td = m.t1d_shape;
  s1.prefilter = vrft::Prefilter::td_squared_normalized();
  RecipeStep s2 = base_step("2 angle loop: flexible VRFT", 1, 1, trial);
  s2.method = TuningMethod::METHOD_FLEXIBLE;
  s2.td = m.t2d_shape;
  s2.prefilter = vrft::Prefilter::td_squared_normalized();
  RecipeStep s3 = base_step("3 validation trial", 1, 1, trial);
  s3.kind = StepKind::kValidate;
  s3.validates_step = 1;
  s3.td = m.t2d_shape;
  RecipeStep s4 = base_step("4 velocity loop: VRFT (PI) from the x5 pulse-train trial", 2, 2, x5);
  s4.method = TuningMethod::METHOD_STANDARD;
  s4.td = m.t3d;
  s4.prefilter = prefilter_from_request(req);
  r.steps = {s1, s2, s3, s4};
  return r;
}

Recipe ups(const wire::TuningRequest& req, const std::vector<const LoopConfig*>& loops) {
  if (loops.size() != 2)
    throw std::invalid_argument("loop_ids: ups needs {current, voltage}, inner first (got " +
                                std::to_string(loops.size()) + ")");
  expect_class(*loops[0], ControllerClass::CTRL_FEEDBACK_GAIN, "loop_ids[0]");
  expect_class(*loops[1], ControllerClass::CTRL_RESONANT, "loop_ids[1]");
  const double ts = loops[1]->descriptor.ts_s;
  const double fs = 1.0 / ts;
  const double p0 = param(req.reference_model, "p0");
  const double f0 = param(req.reference_model, "f0_hz", 60.0);
  // 1/f0 is the period of the sine trials (and the RMS window).
  if (f0 > 0.0 && 1.0 / f0 > vrft::kMaxExcitationDurationS)
    throw std::invalid_argument(over("reference_model.params.f0_hz: its period", 1.0 / f0, "s",
                                     vrft::kMaxExcitationDurationS));
  const double c_f = param(req.reference_model, "c_f_f", 300e-6);
  const double y_step = param(req.reference_model, "load_admittance_s", 0.2);
  if (!(y_step > 0.0))
    throw std::invalid_argument("reference_model.params.load_admittance_s must be > 0 (got " + num(y_step) + ")");
  const double y0 = param(req.reference_model, "y0_s", y_step);
  const auto model = vrft::ups_reference_model(p0, f0, fs);
  wire::ExperimentDesign ms;
  ms.excitation = wire::ExcitationKind::EXC_MULTISINE;
  ms.amplitude = 10.0;
  ms.duration_s = 1.0;
  ms.tones_hz = {10, 60, 100, 150, 200, 300};
  ms.output_limit = req.experiment.output_limit;
  ms.max_saturation_s = req.experiment.max_saturation_s;
  // The identification trials run loaded (the thesis's Y0): the load damps the LC's free ringing
  // from the state the running loop leaves, which unloaded would persist through the whole trial
  // and is not the response to u that VRFT assumes.
  ms.load_step_at_s = 0.0;
  ms.load_step_duration_s = ms.duration_s;
  ms.load_step_admittance_s = y_step;
  // The nominal output, 127 V rms at f0: the baseline and the guarded trials (30 cycles).
  wire::ExperimentDesign sine;
  sine.excitation = wire::ExcitationKind::EXC_SINE;
  sine.amplitude = 127.0 * std::numbers::sqrt2;
  sine.period_s = 1.0 / f0;
  sine.duration_s = 0.5;
  sine.output_limit = req.experiment.output_limit;
  // The load test: the step comes 0.5 s in, once the reference's phase jump at the start of the
  // trial has settled; each step is followed for 2.2 s, past IEEE 944's 2 s.
  wire::ExperimentDesign load = sine;
  load.load_step_at_s = 0.5;
  load.load_step_duration_s = 2.2;
  load.load_step_admittance_s = y_step;
  load.duration_s = 0.5 + 2.0 * 2.2;
  Recipe r;
  r.name = req.recipe;
  RecipeStep s0 = base_step("0 baseline: the voltage loop on the nominal sine", 1, 1, sine);
  s0.kind = StepKind::kValidate;
  s0.td = model.td;
  // Both identification trials start from the state the running loop leaves (a 127 V sine), not
  // from rest as VRFT's filters assume. Their first 0.1 s are not solved: the loaded LC's free
  // response (poles |z| = 0.985 open loop, 0.89 with K_iL = 3.95) and the filters' transients
  // (poles p0 and Td's zeros) have decayed by more than 1e-14 after 2160 samples. Solved from
  // rest instead, the fit leans on the multisine's start-up transient, which a live loop never
  // gives: 1 V left on the capacitor moves the four-pole resonant design's zeros from
  // 0.58 +- 0.21j to -0.28 (services/tuner/core/test/ups_test.cc).
  const double skip_s = 0.1;
  RecipeStep s1 = base_step("1-2 open-loop multisine trial, K_iL by feedback-path VRFT", 0, 0, ms);
  s1.method = TuningMethod::METHOD_FEEDBACK;
  // T_diL as the thesis prints it (eq. 41, without the f_s of the backward difference): only it
  // reproduces the thesis's gains from our plant (K_iL(0.60) = 3.949 against 3.955, K_iL(0.85) =
  // 3.09 against 3.37); the physical [C_f f_s (z-1)/z + Y0] Td gives 0.057 and 1.13. The thesis's
  // gain is also the physically sensible one: u = r - K i_L damps the LC (290 Hz) with
  // zeta = (L_f Y0 + K C_f) / (2 sqrt(L_f C_f)), 1.27 at K = 3.95 against 0.2 at K = 0.06.
  s1.td = vrft::ups_current_model_as_printed(model.td, c_f, y0);
  s1.prefilter = vrft::Prefilter::td_squared();  // UPS eq. 27
  s1.skip_initial_s = skip_s;
  // The multisine is PE of order 12 in exact arithmetic, but at 21.6 kHz its tones (<= 300 Hz)
  // leave every lag direction beyond the third below the gate's rank tolerance: the gate asks
  // for the order the regressor needs (one gain here, the default 2), three for the resonant.

  // K_iL changes the voltage loop's plant, so it is judged with the resonant controller tuned for
  // it: by step 4's guarded trial and step 5's validation, which roll both loops back.
  s1.guarded = false;
  RecipeStep s2 = base_step("3-4 second trial with the current loop closed, resonant VRFT", 1, 1, ms);
  s2.method = TuningMethod::METHOD_STANDARD;
  s2.td = model.td;
  s2.prefilter = prefilter_from_request(req);
  s2.skip_initial_s = skip_s;
  s2.quality.required_pe_order = 3;  // what the tones give at 21.6 kHz (see above)
  s2.zeros_in_right_half_disc = true;
  s2.guard_experiment = sine;
  s2.guard_loop_index = 1;
  s2.guard_td = model.td;
  // The baseline trial tracks the sine to 1e-11 V from its first sample, so the guard's default
  // floor (1e-9) would trip on any residue of the commit at sample 0. An error inside the thesis's
  // settling band (|e| < 1 % of the reference peak, eq. 49) for one cycle is not divergence.
  s2.guard_error_floor = std::pow(0.01 * sine.amplitude, 2) * (fs / f0);
  RecipeStep s3 = base_step("5 load-step validation (IEC 62040-3, IEEE 944)", 1, 1, load);
  s3.kind = StepKind::kValidate;
  s3.validates_step = 2;
  s3.td = model.td;
  s3.envelope = true;
  s3.nominal_rms = 127.0;
  s3.rms_window = static_cast<std::size_t>(std::lround(fs / f0));
  s3.bus_loop_index = 0;
  r.steps = {s0, s1, s2, s3};
  return r;
}

// The recipe the request names (make_recipe() checks the bounds first and the datasets after).
Recipe make_steps(const wire::TuningRequest& request, const std::vector<const LoopConfig*>& loops) {
  const bool own_trial = request.recipe == "generic" || request.recipe == "lpv";
  if (has_trial(request) && !own_trial)
    throw std::invalid_argument("trial: the " + request.recipe +
                                " recipe designs its own trials (trial.amplitude must be 0)");
  if (has_trial(request) && !is_closed_loop(request.trial.excitation))
    throw std::invalid_argument("trial.excitation: the guarded trial runs closed loop (pulse_train, pulse_train_x5, "
                                "sine or ref_steps; got " + enum_name(request.trial.excitation) + ")");
  if (request.recipe == "generic") return generic(request, loops, false);
  if (request.recipe == "lpv") return generic(request, loops, true);
  if (request.recipe == "quadcopter_cascade") return quadcopter(request, loops);
  if (request.recipe == "ups") return ups(request, loops);
  throw std::invalid_argument("recipe must be one of generic, quadcopter_cascade, ups, lpv (got '" + request.recipe + "')");
}

}  // namespace

bool is_closed_loop(wire::ExcitationKind k) {
  return k == wire::ExcitationKind::EXC_PULSE_TRAIN || k == wire::ExcitationKind::EXC_PULSE_TRAIN_X5 ||
         k == wire::ExcitationKind::EXC_SINE || k == wire::ExcitationKind::EXC_REF_STEPS;
}

bool has_trial(const wire::TuningRequest& request) { return request.trial.amplitude != 0.0; }

wire::ExperimentDesign own_trial(const wire::TuningRequest& request) {
  // The trial runs with new gains on a live loop: without limits of its own it keeps the
  // experiment's abort limits and settle time, never none.
  wire::ExperimentDesign t = request.trial;
  if (t.output_limit == 0.0) t.output_limit = request.experiment.output_limit;
  if (t.max_saturation_s == 0.0) t.max_saturation_s = request.experiment.max_saturation_s;
  if (t.settle_s == 0.0) t.settle_s = request.experiment.settle_s;
  return t;
}

wire::ExperimentDesign guard_design(const wire::ExperimentDesign& d) {
  if (is_closed_loop(d.excitation)) return d;
  wire::ExperimentDesign g = d;
  g.excitation = wire::ExcitationKind::EXC_REF_STEPS;
  g.tones_hz.clear();
  g.levels.clear();
  if (!(g.period_s > 0.0)) g.period_s = g.duration_s / 4.0;
  return g;
}

signal::TransferFunction reference_model_from_spec(const wire::ReferenceModelSpec& spec, double ts_s) {
  using vrft::ReferenceKind;
  // The wire's kinds by their word (REF_UPS -> ups), the vocabulary of reference_kind.h.
  std::string word = enum_name(spec.kind);
  word = word.rfind("REF_", 0) == 0 ? word.substr(4) : word;
  for (char& c : word) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  const auto kind = vrft::reference_kind_from_string(word);
  if (!kind)
    throw std::invalid_argument("reference_model.kind: unknown value " + std::to_string(static_cast<int>(spec.kind)));
  vrft::ReferenceParams p;
  p.ts_s = ts_s;
  switch (*kind) {
    case ReferenceKind::kExplicit:
      p.model = checked_tf(spec.model, "reference_model.model");
      break;
    case ReferenceKind::kQuadcopterRate:
    case ReferenceKind::kQuadcopterAngle:
    case ReferenceKind::kQuadcopterVelocity:
      p.t_m_s = horizon_param(spec, "t_m_s", ts_s);
      p.overshoot_percent = param(spec, "overshoot", 5.0);
      break;
    case ReferenceKind::kUps:
      p.p0 = param(spec, "p0");
      p.f0_hz = param(spec, "f0_hz", 60.0);
      p.fs_hz = 1.0 / ts_s;
      break;
    case ReferenceKind::kSecondOrder: {
      p.settling_time_s = horizon_param(spec, "settling_time_s", ts_s);
      if (!(p.settling_time_s >= 4.0 * ts_s))
        throw std::invalid_argument("reference_model.params.settling_time_s must be >= 4 ts_s = " + num(4.0 * ts_s) +
                                    " s (got " + num(p.settling_time_s) + ")");
      p.overshoot = param(spec, "overshoot", 0.0);
      if (!(p.overshoot >= 0.0 && p.overshoot < 1.0))
        throw std::invalid_argument("reference_model.params.overshoot must be in [0, 1) (got " + num(p.overshoot) + ")");
      const double delay = param(spec, "delay_samples", 0.0);
      if (const std::string problem = delay_problem(delay); !problem.empty()) throw std::invalid_argument(problem);
      p.delay_samples = static_cast<int>(delay);
      break;
    }
    case ReferenceKind::kUpsCurrent:
    case ReferenceKind::kUpsCurrentAsPrinted:  // no REF_ value names them
      throw std::invalid_argument("reference_model.kind: unknown value " + std::to_string(static_cast<int>(spec.kind)));
  }
  const TransferFunction td = vrft::make_reference_model(*kind, p).td;
  check_model(td, "reference_model");
  return td;
}

vrft::Prefilter prefilter_from_request(const wire::TuningRequest& request) {
  using wire::FilterKind;
  switch (request.filter) {
    case FilterKind::FILTER_TD_ONE_MINUS_TD: return vrft::Prefilter::td_one_minus_td();
    case FilterKind::FILTER_UNITY: return vrft::Prefilter::unity();
    case FilterKind::FILTER_TD_SQUARED_NORMALIZED: return vrft::Prefilter::td_squared_normalized();
    case FilterKind::FILTER_TD_SQUARED: return vrft::Prefilter::td_squared();
    case FilterKind::FILTER_SPECTRAL: {
      const int n = request.spectral_ar_order == 0 ? vrft::Prefilter::kDefaultArOrder : request.spectral_ar_order;
      if (n < 1 || n > vrft::kMaxSpectralArOrder)
        throw std::invalid_argument("spectral_ar_order must be in [1, " + std::to_string(vrft::kMaxSpectralArOrder) +
                                    "] (got " + std::to_string(n) + ")");
      return vrft::Prefilter::spectral(n);
    }
    case FilterKind::FILTER_USER: {
      const TransferFunction l = checked_tf(request.user_filter, "user_filter");
      if (!l.is_proper() || !l.is_stable()) throw std::invalid_argument("user_filter must be proper and stable");
      return vrft::Prefilter::custom(l);
    }
  }
  throw std::invalid_argument("filter: unknown value " + std::to_string(static_cast<int>(request.filter)));
}

std::string request_bounds_problem(const wire::TuningRequest& r) {
  const std::string& id = r.job_id;
  if (id.size() > vrft::kMaxJobIdLength)
    return over("job_id", static_cast<double>(id.size()), "characters", static_cast<double>(vrft::kMaxJobIdLength));
  const auto alnum = [](char c) { return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9'); };
  bool id_ok = !id.empty() && alnum(id[0]);
  for (char c : id) id_ok = id_ok && (alnum(c) || c == '.' || c == '_' || c == '-');
  if (!id_ok)
    return "job_id must be 1 to " + std::to_string(vrft::kMaxJobIdLength) +
           " characters from A-Z a-z 0-9 . _ -, the first a letter or a digit (got '" + id + "')";
  if (r.loop_ids.size() > vrft::kMaxLoopsPerJob)
    return over("loop_ids", static_cast<double>(r.loop_ids.size()), "loops", static_cast<double>(vrft::kMaxLoopsPerJob));
  if (auto p = tf_problem(r.reference_model.model, "reference_model.model"); !p.empty()) return p;
  if (auto p = tf_problem(r.user_filter, "user_filter"); !p.empty()) return p;
  if (r.reference_model.params.size() > vrft::kMaxModelParams)
    return over("reference_model.params", static_cast<double>(r.reference_model.params.size()), "parameters",
                static_cast<double>(vrft::kMaxModelParams));
  for (const auto& p : r.reference_model.params)
    if (p.name == "delay_samples")
      if (auto d = delay_problem(p.value); !d.empty()) return d;
  if (auto p = design_problem(r.experiment, "experiment"); !p.empty()) return p;
  if (auto p = design_problem(r.trial, "trial"); !p.empty()) return p;
  if (r.experiment_timeout_s > vrft::kMaxExperimentTimeoutS)
    return over("experiment_timeout_s", r.experiment_timeout_s, "s", vrft::kMaxExperimentTimeoutS);
  if (r.job_timeout_s > vrft::kMaxJobTimeoutS) return over("job_timeout_s", r.job_timeout_s, "s", vrft::kMaxJobTimeoutS);
  return "";
}

Recipe make_recipe(const wire::TuningRequest& request, const std::vector<const LoopConfig*>& loops) {
  if (const std::string p = request_bounds_problem(request); !p.empty()) throw std::invalid_argument(p);
  Recipe r = make_steps(request, loops);
  // Each step's datasets (the experiment's, the guarded trial's) at the ts_s of the loop measured.
  for (const auto& s : r.steps) {
    const double ts = loops.at(s.loop_index)->descriptor.ts_s;
    if (!(ts > 0.0)) continue;
    for (const auto& [d, field] : {std::pair{&s.experiment, "experiment"},
                                   std::pair{&s.guard_experiment, has_trial(request) ? "trial" : "experiment"}}) {
      const double samples = run_time_s(*d) / ts;
      if (samples > static_cast<double>(vrft::kMaxLiveDatasetSamples))
        throw std::invalid_argument(over(std::string(field) + ".duration_s: step '" + s.name + "' at ts_s " + num(ts),
                                         samples, "samples", static_cast<double>(vrft::kMaxLiveDatasetSamples)));
    }
  }
  return r;
}

}  // namespace sintonia::tuner
