#include "sintonia/tuner/spec.h"

#include <cctype>
#include <cmath>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string_view>
#include <utility>

#include "sintonia/control/lpv_controller.h"
#include "sintonia/vrft/limits.h"
#include "sintonia/vrft/reference_kind.h"

namespace sintonia::tuner {

using signal::TransferFunction;

namespace {

// The reader's error about a key in the spec's words: "pi.spec:5: spec: so.delay must be ...".
template <class F>
auto spec_words(F f) -> decltype(f()) {
  try {
    return f();
  } catch (const config::ConfigError& e) {
    throw std::invalid_argument(e.where() + ": spec: " + e.key() + " " + e.problem());
  }
}

}  // namespace

Spec Spec::parse(std::istream& in, const std::string& source) {
  std::ostringstream text;
  text << in.rdbuf();
  config::ConfigFile f = config::parse_config_text(text.str(), source, config::Format{false, {}});
  return Spec(std::move(f.sections.front()));
}

void Spec::set(const std::string& key, const std::string& value) { kv_.set({key, value, "--set", 0}); }

std::string Spec::get(const std::string& key, const std::string& def) const { return kv_.text_or(key, def); }

std::string Spec::require(const std::string& key) const {
  return spec_words([&] { return kv_.text(key); });
}

double Spec::get_double(const std::string& key, double def) const {
  return spec_words([&] { return kv_.number_or(key, def); });
}

double Spec::require_double(const std::string& key) const {
  return spec_words([&] { return kv_.number(key); });
}

int Spec::get_int(const std::string& key, int def, int lo, int hi) const {
  return static_cast<int>(spec_words([&] { return kv_.integer_or(key, def, lo, hi); }));
}

bool Spec::get_bool(const std::string& key, bool def) const {
  return spec_words([&] { return kv_.boolean_or(key, def); });
}

std::vector<double> Spec::get_list(const std::string& key, std::size_t max_size) const {
  const std::vector<double> out = spec_words([&] { return kv_.numbers(key); });
  const std::string where = kv_.where(key);
  if (out.size() > max_size) {
    throw std::invalid_argument(where + ": spec: " + key + ": " + std::to_string(out.size()) + " values, at most " +
                                std::to_string(max_size));
  }
  if (out.empty()) throw std::invalid_argument(where + ": spec: " + key + " must list at least one number");
  return out;
}

namespace {

using Keys = std::vector<std::pair<std::string_view, std::string_view>>;

// m with each word that keys names (a C++ parameter name, not after a '.') replaced by its spec
// key: "f0_hz must be in (0, fs_hz/2)" -> "ups.f0_hz must be in (0, ups.fs_hz/2)".
std::string with_keys(const std::string& m, Keys keys) {
  const auto word = [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; };
  std::string out;
  for (std::size_t i = 0; i < m.size();) {
    if (!word(m[i])) {
      out += m[i++];
      continue;
    }
    std::size_t j = i;
    while (j < m.size() && word(m[j])) ++j;
    std::string_view w(m.data() + i, j - i);
    if (i == 0 || m[i - 1] != '.')
      for (const auto& [from, to] : keys)
        if (w == from) w = to;
    out += w;
    i = j;
  }
  return out;
}

// f() (a designer or a constructor), its std::invalid_argument rethrown naming the spec's keys.
template <class F>
auto keyed(Keys keys, F f) -> decltype(f()) {
  try {
    return f();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument("spec: " + with_keys(e.what(), keys));
  }
}

// A model's time (so.settling_time_s, quad.t_m_s) over its sample time: at most
// kMaxModelHorizonSamples samples.
void check_horizon(double t_s, const char* key, double ts_s, const char* ts_key) {
  if (ts_s > 0.0 && t_s / ts_s > vrft::kMaxModelHorizonSamples) {
    std::ostringstream os;
    os << "spec: " << key << " / " << ts_key << ": " << t_s / ts_s << " samples, at most " << vrft::kMaxModelHorizonSamples;
    throw std::invalid_argument(os.str());
  }
}

TransferFunction coefficients_tf(const Spec& s, const std::string& prefix) {
  const auto num = s.get_list(prefix + ".num", vrft::kMaxTfCoefficients);
  const auto den = s.get_list(prefix + ".den", vrft::kMaxTfCoefficients);
  const std::string n = prefix + ".num", d = prefix + ".den";
  return keyed({{"num", n}, {"den", d}}, [&] { return TransferFunction(num, den); });
}

TransferFunction read_reference(const Spec& s, vrft::Method method, std::string& desc) {
  using vrft::ReferenceKind;
  const std::string word = s.get("reference", "explicit");
  const auto kind = vrft::reference_kind_from_string(word);
  if (!kind)
    throw std::invalid_argument("spec: reference must be explicit, quadcopter_rate, quadcopter_angle, "
                                "quadcopter_velocity, ups, ups_current, ups_current_as_printed or second_order (got '" + word + "')");
  vrft::ReferenceParams p;
  Keys keys{};
  switch (*kind) {
    case ReferenceKind::kExplicit:
      p.model = coefficients_tf(s, "td");
      break;
    case ReferenceKind::kQuadcopterRate:
    case ReferenceKind::kQuadcopterAngle:
    case ReferenceKind::kQuadcopterVelocity:
      p.t_m_s = s.get_double("quad.t_m_s", 0.0136);
      p.ts_s = s.get_double("quad.ts_s", 0.0041);
      p.overshoot_percent = s.get_double("quad.overshoot_percent", 5.0);
      check_horizon(p.t_m_s, "quad.t_m_s", p.ts_s, "quad.ts_s");
      keys = {{"t_m_s", "quad.t_m_s"}, {"ts_s", "quad.ts_s"}, {"overshoot_percent", "quad.overshoot_percent"}};
      break;
    case ReferenceKind::kUps:
    case ReferenceKind::kUpsCurrent:
    case ReferenceKind::kUpsCurrentAsPrinted:
      p.fs_hz = s.get_double("ups.fs_hz", 21600.0);
      p.p0 = s.require_double("ups.p0");
      p.f0_hz = s.get_double("ups.f0_hz", 60.0);
      if (*kind != ReferenceKind::kUps) {
        p.c_f_f = s.get_double("ups.c_f_f", 300e-6);
        p.y0_s = s.get_double("ups.y0_s", *kind == ReferenceKind::kUpsCurrentAsPrinted ? 0.2 : 0.0);
      }
      keys = {{"p0", "ups.p0"}, {"f0_hz", "ups.f0_hz"}, {"fs_hz", "ups.fs_hz"}, {"c_f_f", "ups.c_f_f"}, {"y0_s", "ups.y0_s"}};
      break;
    case ReferenceKind::kSecondOrder:
      if (s.has("so.zero")) p.zero_z = s.require_double("so.zero");
      p.settling_time_s = s.require_double("so.settling_time_s");
      p.overshoot = s.get_double("so.overshoot", 0.0);
      p.ts_s = s.require_double("so.ts_s");
      p.delay_samples = s.get_int("so.delay", 0, 0, vrft::kMaxDesignerDelaySamples);
      check_horizon(p.settling_time_s, "so.settling_time_s", p.ts_s, "so.ts_s");
      keys = {{"settling_time_s", "so.settling_time_s"}, {"overshoot", "so.overshoot"}, {"ts_s", "so.ts_s"},
              {"zero_z", "so.zero"}, {"delay_samples", "so.delay"}};
      break;
  }
  const vrft::ReferenceModel m = keyed(keys, [&] { return vrft::make_reference_model(*kind, p); });
  if ((*kind == ReferenceKind::kQuadcopterRate || *kind == ReferenceKind::kQuadcopterAngle) &&
      method != vrft::Method::kFlexible)
    throw std::invalid_argument("spec: reference " + word + " is Td(k, z) with k free: use method = flexible");
  desc = m.description;
  return m.td;
}

}  // namespace

DesignSetup make_setup(const Spec& s) {
  DesignSetup d;
  using vrft::Method;
  const std::string method = s.get("method", "standard");
  const auto m = vrft::method_from_string(method);
  if (!m)
    throw std::invalid_argument("spec: method must be standard, iv, flexible, lpv, feedback or joint (got '" + method + "')");
  d.design.method = *m;
  d.controller_kind = s.get("controller", *m == Method::kLpv ? "lpv_pid" : (*m == Method::kFeedback ? "feedback_gain" : "pi"));
  const std::string& c = d.controller_kind;
  auto& beta = d.design.beta;
  auto& lpv = d.design.lpv;
  if (c == "p") {
    beta = control::PController().basis();
    d.param_names = {"kp"};
  } else if (c == "pi") {
    beta = control::PiController().basis();
    d.param_names = {"rho", "varrho"};
  } else if (c == "pid") {
    beta = control::PidController().basis();
    d.param_names = {"kp", "ki", "kd"};
  } else if (c == "resonant") {
    d.resonant_poles = s.get_int("resonant.poles", 2, 2, 4);  // before the basis of that many monomials
    d.resonant_f0_hz = s.get_double("resonant.f0_hz", 60.0);
    d.resonant_fs_hz = s.get_double("resonant.fs_hz", 21600.0);
    beta = keyed({{"num_poles", "resonant.poles"}, {"f0_hz", "resonant.f0_hz"}, {"fs_hz", "resonant.fs_hz"}}, [&] {
      return control::ResonantController(d.resonant_poles, d.resonant_f0_hz, d.resonant_fs_hz).basis();
    });
    for (int i = 0; i <= d.resonant_poles; ++i) d.param_names.push_back("rho_z^" + std::to_string(d.resonant_poles - i));
  } else if (c == "feedback_gain") {
    beta = control::FeedbackGain().basis();
    d.param_names = {"k"};
  } else if (c == "lpv_pid" || c == "lpv") {
    if (*m != Method::kLpv) throw std::invalid_argument("spec: controller " + c + " needs method = lpv");
    const int max_p = static_cast<int>(vrft::kMaxControllerParameters);
    const int deg = s.get_int("lpv.basis_degree", 1, 0, max_p - 1);
    if (c == "lpv") {
      lpv.q = s.get_list("lpv.q", vrft::kMaxTfCoefficients);
      if (lpv.q[0] != 1.0) throw std::invalid_argument("spec: lpv.q must start with q0 = 1 (Q(z^-1) monic)");
      lpv.n = static_cast<std::size_t>(s.get_int("lpv.n", 3, 1, max_p));
    }
    // Theta is n x (deg + 1): the regression's parameters.
    if (lpv.n * static_cast<std::size_t>(deg + 1) > vrft::kMaxControllerParameters)
      throw std::invalid_argument("spec: lpv.n x (lpv.basis_degree + 1) = " + std::to_string(lpv.n) + " x " +
                                  std::to_string(deg + 1) + " parameters, at most " + std::to_string(max_p));
    lpv.basis = control::ScheduleBasis::monomials(deg);
    for (std::size_t i = 0; i < lpv.n; ++i)
      for (std::size_t j = 0; j < lpv.basis.size(); ++j)
        d.param_names.push_back("theta_" + std::to_string(i) + "_" + lpv.basis.names[j]);
  } else {
    throw std::invalid_argument("spec: controller must be p, pi, pid, resonant, feedback_gain, lpv_pid or lpv (got '" + c + "')");
  }
  if (*m == Method::kLpv && c != "lpv_pid" && c != "lpv") throw std::invalid_argument("spec: method lpv needs controller lpv_pid or lpv");
  if (*m == Method::kJoint) d.param_names.push_back("k_il");

  d.design.td = read_reference(s, *m, d.td_description);
  const std::string pf = s.get("prefilter", vrft::to_string(vrft::default_prefilter(*m)));
  const auto kind = vrft::prefilter_kind_from_string(pf);
  if (!kind)
    throw std::invalid_argument("spec: prefilter must be td_one_minus_td, unity, td_squared_normalized, td_squared, "
                                "spectral or user (got '" + pf + "')");
  vrft::Prefilter& l = d.design.prefilter;
  l.kind = *kind;
  if (*kind == vrft::Prefilter::Kind::kSpectral)
    l.ar_order = s.get_int("prefilter.ar_order", vrft::Prefilter::kDefaultArOrder, 1, vrft::kMaxSpectralArOrder);
  if (*kind == vrft::Prefilter::Kind::kUser) l.user = coefficients_tf(s, "prefilter");
  // Checked against each experiment's rows when the data are read (load_experiments).
  vrft::Options& o = d.design.options;
  o.skip_initial_rows = static_cast<std::size_t>(
      s.get_int("options.skip_initial_rows", 0, 0, static_cast<int>(vrft::kMaxDatasetSamples)));
  o.reject_bad_zeros = s.get_bool("options.reject_bad_zeros", false);
  o.rank_tolerance = s.get_double("options.rank_tolerance", 1e-10);
  d.col_u = s.get("columns.u", "u");
  d.col_y = s.get("columns.y", "y");
  if (*m == Method::kLpv) d.col_p = s.get("columns.p", "p");
  if (*m == Method::kJoint) d.col_i_l = s.get("columns.i_l", "i_l");
  d.col_r = s.get("columns.r", "r");
  return d;
}

std::unique_ptr<control::Controller> make_controller(const DesignSetup& s, const std::vector<double>& g,
                                                     const control::ScheduleRange& range) {
  const std::size_t need = s.param_names.size() - (s.design.method == vrft::Method::kJoint ? 1 : 0);
  if (g.size() != need)
    throw std::invalid_argument("gains must have " + std::to_string(need) + " values for controller " +
                                s.controller_kind + " (got " + std::to_string(g.size()) + ")");
  const std::string& c = s.controller_kind;
  if (c == "p") return std::make_unique<control::PController>(g[0]);
  if (c == "pi") return std::make_unique<control::PiController>(g[0], g[1]);
  if (c == "pid") return std::make_unique<control::PidController>(g[0], g[1], g[2]);
  if (c == "resonant")
    return std::make_unique<control::ResonantController>(s.resonant_poles, s.resonant_f0_hz, s.resonant_fs_hz, g);
  if (c == "feedback_gain") return std::make_unique<control::FeedbackGain>(g[0]);
  const std::size_t m = s.design.lpv.basis.size();
  Eigen::MatrixXd th(static_cast<Eigen::Index>(s.design.lpv.n), static_cast<Eigen::Index>(m));
  for (std::size_t i = 0; i < s.design.lpv.n; ++i)
    for (std::size_t j = 0; j < m; ++j) th(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = g[i * m + j];
  return std::make_unique<control::LpvController>(s.design.lpv.q, s.design.lpv.n, s.design.lpv.basis, th, range);
}

}  // namespace sintonia::tuner
