#include "sintonia/controller/experiment_design.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace sintonia::controller {
namespace {

// "No limit" as a finite number, since the supervisor wants finite limits.
constexpr double kNoLimit = 1e300;

[[noreturn]] void fail(const std::string& field, const std::string& rule, double got) {
  std::ostringstream os;
  os << field << " must be " << rule << " (got " << got << ")";
  throw std::invalid_argument(os.str());
}

std::int64_t period_samples(double period_s, double ts_s) {
  if (!std::isfinite(period_s) || period_s <= 0.0) fail("period_s", "finite and > 0", period_s);
  const auto n = static_cast<std::int64_t>(std::llround(period_s / ts_s));
  if (n < 1) fail("period_s", "at least one sample ts_s", period_s);
  return n;
}

StepSequenceSpec alternating_steps(const ExperimentDesign& d, double ts_s) {
  const std::int64_t per = period_samples(d.period_s, ts_s);
  const auto own = static_cast<std::int64_t>(d.levels.size()) * per;
  const bool whole = !d.levels.empty() && d.duration_s == 0.0;
  if (!whole && (!std::isfinite(d.duration_s) || d.duration_s <= 0.0))
    fail("duration_s", d.levels.empty() ? "finite and > 0" : "finite and >= 0 (0: the whole sequence of levels)",
         d.duration_s);
  const auto total = whole ? own : static_cast<std::int64_t>(std::llround(d.duration_s / ts_s));
  if (!d.levels.empty() && total > own)
    fail("duration_s", "at most levels × period_s (" + std::to_string(own) + " samples)", d.duration_s);
  for (std::size_t i = 0; i < d.levels.size(); ++i)
    if (!std::isfinite(d.levels[i])) fail("levels[" + std::to_string(i) + "]", "finite", d.levels[i]);
  StepSequenceSpec s;
  s.ts_s = ts_s;
  double sign = 1.0;
  for (std::int64_t done = 0; done < total; done += per) {
    const std::int64_t n = std::min(per, total - done);
    const double shape = d.levels.empty() ? sign : d.levels[s.levels.size()];
    s.levels.push_back(d.offset + shape * d.amplitude);
    s.durations_s.push_back(static_cast<double>(n) * ts_s);
    sign = -sign;
    if (s.levels.size() > 1000000) fail("period_s", "long enough for at most 1e6 steps", d.period_s);
  }
  return s;
}

}  // namespace

ExperimentPlan make_experiment_plan(const std::string& experiment_id, const ExperimentDesign& d,
                                    const LoopSpec& loop, const ExperimentBounds& bounds) {
  validate_loop_spec(loop);
  if (experiment_id.empty()) throw std::invalid_argument("experiment_id must be non-empty");
  if (!std::isfinite(d.amplitude) || d.amplitude <= 0.0) fail("amplitude", "finite and > 0", d.amplitude);
  if (!std::isfinite(d.offset)) fail("offset", "finite", d.offset);
  if (!std::isfinite(d.output_limit) || d.output_limit < 0.0) fail("output_limit", "finite and >= 0 (0 = none)", d.output_limit);
  if (!std::isfinite(d.max_saturation_s) || d.max_saturation_s < 0.0) {
    fail("max_saturation_s", "finite and >= 0 (0 = none)", d.max_saturation_s);
  }
  if (!d.levels.empty() && d.excitation != ExcitationKind::kSteps && d.excitation != ExcitationKind::kRefSteps)
    throw std::invalid_argument("levels must be empty except for steps and ref_steps (got " +
                                std::to_string(d.levels.size()) + " levels)");
  const double ts = loop.ts_s;
  ExperimentPlan plan;
  plan.experiment_id = experiment_id;
  switch (d.excitation) {
    case ExcitationKind::kMultiSine:
      if (d.offset != 0.0) fail("offset", "0 for a multi-sine (use a relative experiment)", d.offset);
      plan.kind = ExperimentKind::kOpenLoop;
      plan.signal = std::make_shared<MultiSine>(MultiSineSpec{d.tones_hz, d.amplitude, ts, d.duration_s, {}}, bounds);
      break;
    case ExcitationKind::kSquare:
      plan.kind = ExperimentKind::kOpenLoop;
      plan.signal = std::make_shared<SquareWave>(SquareWaveSpec{d.amplitude, d.period_s, ts, d.duration_s, d.offset}, bounds);
      break;
    case ExcitationKind::kPrbs: {
      if (d.offset != 0.0) fail("offset", "0 for a PRBS", d.offset);
      plan.kind = ExperimentKind::kOpenLoop;
      const std::int64_t hold = period_samples(d.period_s, ts);
      const double samples = std::isfinite(d.duration_s) ? d.duration_s / ts : 0.0;
      int order = 2;
      while (order < 20 && static_cast<double>((std::int64_t{1} << order) - 1) * static_cast<double>(hold) < samples) ++order;
      plan.signal = std::make_shared<Prbs>(PrbsSpec{d.amplitude, order, d.seed, hold, ts, d.duration_s}, bounds);
      break;
    }
    case ExcitationKind::kSteps:
    case ExcitationKind::kRefSteps:
      plan.kind = d.excitation == ExcitationKind::kSteps ? ExperimentKind::kOpenLoop : ExperimentKind::kClosedLoop;
      plan.signal = std::make_shared<StepSequence>(alternating_steps(d, ts), bounds);
      break;
    case ExcitationKind::kPulseTrain:
    case ExcitationKind::kPulseTrainX5: {
      if (d.offset != 0.0) fail("offset", "0 for a pulse train (use a relative experiment)", d.offset);
      plan.kind = ExperimentKind::kClosedLoop;
      const PulseTrainSpec s = d.excitation == ExcitationKind::kPulseTrain ? quad_pulse_train_spec(d.amplitude, ts)
                                                                           : quad_pulse_train_x5_spec(d.amplitude, ts);
      ExperimentBounds b = bounds;
      if (d.duration_s > 0.0) b.max_duration_s = std::min(b.max_duration_s, d.duration_s);
      plan.signal = std::make_shared<PulseTrain>(s, b);
      break;
    }
    case ExcitationKind::kSine: {
      plan.kind = ExperimentKind::kClosedLoop;
      if (!std::isfinite(d.period_s) || d.period_s <= 0.0) fail("period_s", "finite and > 0", d.period_s);
      plan.signal = std::make_shared<Sinusoid>(SinusoidSpec{d.amplitude, 1.0 / d.period_s, ts, d.duration_s, 0.0, d.offset}, bounds);
      // At least one period to settle, then in phase with a running sine of the same period.
      plan.settle_steps = std::llround(d.period_s / ts);
      plan.start_wait_max = plan.settle_steps;
      break;
    }
    default:
      fail("excitation", "a known excitation kind", static_cast<double>(d.excitation));
  }
  const double lim = d.output_limit > 0.0 ? d.output_limit : kNoLimit;
  plan.limits.output_min = -lim;
  plan.limits.output_max = lim;
  plan.limits.max_saturation_s = d.max_saturation_s > 0.0 ? d.max_saturation_s : kNoLimit;
  // The duration cap is the signal's own length (already bounded by bounds.max_duration_s).
  plan.limits.max_duration_s = static_cast<double>(plan.signal->length()) * ts;
  plan.relative_to_start = false;
  if (!std::isfinite(d.load_step_admittance_s) || d.load_step_admittance_s < 0.0)
    fail("load_step_admittance_s", "finite and >= 0 (0 = no load step)", d.load_step_admittance_s);
  if (d.load_step_admittance_s > 0.0) {
    if (!std::isfinite(d.load_step_at_s) || d.load_step_at_s < 0.0)
      fail("load_step_at_s", "finite and >= 0", d.load_step_at_s);
    if (!std::isfinite(d.load_step_duration_s) || d.load_step_duration_s <= 0.0)
      fail("load_step_duration_s", "finite and > 0", d.load_step_duration_s);
    plan.load_from = std::llround(d.load_step_at_s / ts);
    plan.load_to = std::llround((d.load_step_at_s + d.load_step_duration_s) / ts);
    if (plan.load_to > plan.signal->length()) {
      std::ostringstream rule;
      rule << "such that the load step ends within the experiment (" << static_cast<double>(plan.signal->length()) * ts
           << " s)";
      fail("load_step_duration_s", rule.str(), d.load_step_duration_s);
    }
    plan.load_admittance_s = d.load_step_admittance_s;
  }
  if (!std::isfinite(d.settle_s) || d.settle_s < 0.0 || d.settle_s > bounds.max_duration_s) {
    std::ostringstream rule;
    rule << "finite, >= 0 and at most the loop's max_duration_s " << bounds.max_duration_s;
    fail("settle_s", rule.str(), d.settle_s);
  }
  plan.settle_steps = std::max(plan.settle_steps, static_cast<std::int64_t>(std::llround(d.settle_s / ts)));
  return plan;
}

}  // namespace sintonia::controller
