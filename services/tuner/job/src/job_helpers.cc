#include <cmath>
#include <limits>

#include "job_engine_impl.h"
#include "sintonia/signal/filter.h"
#include "sintonia/text/text.h"

namespace sintonia::tuner::detail {

std::string key(const std::string& asset, const std::string& loop) { return asset + "/" + loop; }

// Numbers in messages as an ostream prints them (6 significant digits).
std::string num(double v) { return text::num(v, 6); }

namespace {
bool finite(double v) { return std::isfinite(v); }
}  // namespace

// First non-finite number of an experiment design, named by its field under `prefix`, or "".
std::string first_non_finite(const wire::ExperimentDesign& e, const std::string& prefix) {
  const std::pair<const char*, double> scalars[] = {
      {"amplitude", e.amplitude},           {"offset", e.offset},
      {"duration_s", e.duration_s},         {"period_s", e.period_s},
      {"output_limit", e.output_limit},     {"max_saturation_s", e.max_saturation_s},
      {"load_step_at_s", e.load_step_at_s}, {"load_step_duration_s", e.load_step_duration_s},
      {"load_step_admittance_s", e.load_step_admittance_s}, {"settle_s", e.settle_s}};
  for (const auto& [name, v] : scalars)
    if (!finite(v)) return prefix + "." + name + " must be finite (got " + num(v) + ")";
  for (std::size_t i = 0; i < e.tones_hz.size(); ++i)
    if (!finite(e.tones_hz[i])) return prefix + ".tones_hz[" + std::to_string(i) + "] must be finite";
  for (std::size_t i = 0; i < e.levels.size(); ++i)
    if (!finite(e.levels[i])) return prefix + ".levels[" + std::to_string(i) + "] must be finite";
  return "";
}

// First non-finite number of the request, named by its field, or "".
std::string first_non_finite(const wire::TuningRequest& r) {
  if (auto m = first_non_finite(r.experiment, "experiment"); !m.empty()) return m;
  for (const auto& [name, v] : {std::pair<const char*, double>{"experiment_timeout_s", r.experiment_timeout_s},
                                {"job_timeout_s", r.job_timeout_s}})
    if (!finite(v)) return std::string(name) + " must be finite (got " + num(v) + ")";
  if (auto m = first_non_finite(r.trial, "trial"); !m.empty()) return m;
  for (const auto& p : r.reference_model.params)
    if (!finite(p.value)) return "reference_model.params." + p.name + " must be finite (got " + num(p.value) + ")";
  auto tf = [](const wire::TransferFunction& t, const std::string& f) -> std::string {
    for (std::size_t i = 0; i < t.num.size(); ++i)
      if (!finite(t.num[i])) return f + ".num[" + std::to_string(i) + "] must be finite";
    for (std::size_t i = 0; i < t.den.size(); ++i)
      if (!finite(t.den[i])) return f + ".den[" + std::to_string(i) + "] must be finite";
    return "";
  };
  if (auto m = tf(r.reference_model.model, "reference_model.model"); !m.empty()) return m;
  return tf(r.user_filter, "user_filter");
}

// Td's output for a trial whose loop starts at rest at `rest`: rest + Td (r - rest), the filter
// from rest (see operating_point).
std::vector<double> filtered(const TransferFunction& td, const std::vector<double>& r, double rest) {
  signal::Filter f(td);
  std::vector<double> out(r.size());
  for (std::size_t k = 0; k < r.size(); ++k) out[k] = rest + f.step(r[k] - rest);
  return out;
}

// mean[(y - Td r)^2], Td's output as above.
double measured_jmr(const TransferFunction& td, const std::vector<double>& r, const std::vector<double>& y,
                    double rest) {
  if (r.size() != y.size() || r.empty()) return std::numeric_limits<double>::quiet_NaN();
  const std::vector<double> ym = filtered(td, r, rest);
  double s = 0.0;
  for (std::size_t k = 0; k < r.size(); ++k) s += (y[k] - ym[k]) * (y[k] - ym[k]);
  return s / static_cast<double>(r.size());
}

// Where a trial's loop rests when it starts. An LPV loop runs a nonlinear plant at an operating
// point (the CSTR at y = 0.1, u = 6.4): its trials start at rest at their first output y(0), which
// precedes the trial's first input, while the VRFT, ARX and reference-model filters start from
// rest at 0, so they work in deviations from y(0). (u is used as recorded: the input before the
// trial is not in the dataset, and u(0) is already the excitation.) Other loops' trials start at 0
// or in a periodic steady state (the UPS sine), where a first sample is no rest point: 0.
bool at_operating_point(const RecipeStep& st) { return st.method == wire::TuningMethod::METHOD_LPV; }
double operating_point(const RecipeStep& st, const std::vector<double>& x) {
  return at_operating_point(st) && !x.empty() ? x.front() : 0.0;
}

std::vector<double> minus(const std::vector<double>& x, double x0) {
  std::vector<double> out(x);
  for (double& v : out) v -= x0;
  return out;
}

bool closed_loop_excitation(wire::ExcitationKind k) { return is_closed_loop(k); }

// The controller's zeros as figures: zero_<i>_re, zero_<i>_im, max_zero_modulus, min_zero_real_part.
void zeros_figures(const TransferFunction& c, std::vector<wire::NamedValue>& figures) {
  const Eigen::VectorXcd z = c.zeros();
  double max_mod = 0.0, min_re = std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < z.size(); ++i) {
    const std::string n = "zero_" + std::to_string(i);
    figures.push_back({n + "_re", z(i).real()});
    figures.push_back({n + "_im", z(i).imag()});
    max_mod = std::max(max_mod, std::abs(z(i)));
    min_re = std::min(min_re, z(i).real());
  }
  figures.push_back({"max_zero_modulus", max_mod});
  figures.push_back({"min_zero_real_part", min_re});
}

// Whether the job waits on an experiment it started (its ack or its end, tuning or guarded trial).
bool experiment_in_flight(Wait w) {
  return w == Wait::kExpAck || w == Wait::kExpEnd || w == Wait::kGuardAck || w == Wait::kGuardEnd;
}


}  // namespace sintonia::tuner::detail
