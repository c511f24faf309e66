#include "sintonia/plantsim/plant_host.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <sstream>
#include <stdexcept>

#include "sintonia/plantsim/check.h"
#include "sintonia/plantsim/cstr.h"
#include "sintonia/plantsim/lpv_plant.h"
#include "sintonia/plantsim/quad_roll_axis.h"
#include "sintonia/plantsim/ups_inverter.h"

namespace sintonia::plantsim {
namespace {

// 2^53: the largest range in which every integer is a double, so a seed round-trips exactly
constexpr double kMaxExactInteger = 9007199254740992.0;

std::int64_t to_integer(std::string_view field, double v, double lo, double hi) {
  if (!(std::isfinite(v) && std::floor(v) == v && v >= lo && v <= hi)) {
    std::ostringstream os;
    os.precision(17);
    os << field << " must be an integer in [" << lo << ", " << hi << "] (got " << v << ")";
    throw std::invalid_argument(os.str());
  }
  return static_cast<std::int64_t>(v);
}

// One accepted parameter of a kind: how it writes into the Params struct P.
template <class P>
struct Binding {
  std::string name;
  std::function<void(P&, double)> set;
};

template <class P>
Binding<P> field(std::string name, double P::*member) {
  return {std::move(name), [member](P& p, double v) { p.*member = v; }};
}

template <class P>
Binding<P> seed_field() {
  return {"noise_seed", [](P& p, double v) {
            p.noise_seed = static_cast<std::uint64_t>(to_integer("noise_seed", v, 0, kMaxExactInteger));
          }};
}

template <class P>
Binding<P> substeps_field() {
  return {"substeps", [](P& p, double v) {
            p.substeps = static_cast<int>(to_integer("substeps", v, 1, 100000));
          }};
}

// Applies the map through the bindings; unknown names throw listing the allowed ones.
template <class P>
void apply(std::string_view kind, const ParamMap& params, const std::vector<Binding<P>>& bindings,
           const std::vector<std::string>& extra_names, P& p) {
  for (const auto& param : params) {
    const std::string& name = param.first;  // not a structured binding: clang 14 cannot capture one
    const double value = param.second;
    const auto it = std::find_if(bindings.begin(), bindings.end(),
                                 [&](const Binding<P>& b) { return b.name == name; });
    if (it != bindings.end()) {
      it->set(p, value);
    } else if (std::find(extra_names.begin(), extra_names.end(), name) == extra_names.end()) {
      std::string allowed;
      for (const auto& n : parameter_names(kind)) allowed += (allowed.empty() ? "" : ", ") + n;
      throw std::invalid_argument("unknown parameter \"" + name + "\" for kind " +
                                  std::string(kind) + "; allowed: " + allowed);
    }
  }
}

const std::vector<Binding<QuadRollAxis::Params>>& quad_bindings() {
  using P = QuadRollAxis::Params;
  static const std::vector<Binding<P>> kB{
      field("ts_s", &P::ts_s),
      field("t_m_s", &P::t_m_s),
      field("b_rad_s2", &P::b_rad_s2),
      field("k_drag_per_m", &P::k_drag_per_m),
      field("g_m_s2", &P::g_m_s2),
      field("u_min", &P::u_min),
      field("u_max", &P::u_max),
      field("noise_rate_rad_s", &P::noise_rate_rad_s),
      field("noise_angle_rad", &P::noise_angle_rad),
      field("noise_velocity_m_s", &P::noise_velocity_m_s),
      seed_field<P>(),
      field("wind_const_m_s", &P::wind_const_m_s),
      field("gust_amplitude_m_s", &P::gust_amplitude_m_s),
      field("gust_start_s", &P::gust_start_s),
      field("gust_duration_s", &P::gust_duration_s),
      field("turbulence_std_m_s", &P::turbulence_std_m_s),
      field("turbulence_tau_s", &P::turbulence_tau_s),
      field("filter_cutoff_hz", &P::filter_cutoff_hz),
      field("rate0_rad_s", &P::rate0_rad_s),
      field("angle0_rad", &P::angle0_rad),
      field("velocity0_m_s", &P::velocity0_m_s),
  };
  return kB;
}

const std::vector<Binding<UpsInverter::Params>>& ups_bindings() {
  using P = UpsInverter::Params;
  static const std::vector<Binding<P>> kB{
      field("l_f_h", &P::l_f_h),
      field("c_f_f", &P::c_f_f),
      field("r_l_ohm", &P::r_l_ohm),
      field("vcc_v", &P::vcc_v),
      field("fs_hz", &P::fs_hz),
      field("noise_v_out_v", &P::noise_v_out_v),
      field("noise_i_l_a", &P::noise_i_l_a),
      seed_field<P>(),
      field("v0_v", &P::v0_v),
      field("i0_a", &P::i0_a),
  };
  return kB;
}
const std::vector<std::string> kUpsLoadNames{"load_admittance_s", "load_step_at_s",
                                             "load_step_admittance_s", "load_restore_at_s"};

const std::vector<Binding<LpvPlant::Params>>& lpv_bindings() {
  using P = LpvPlant::Params;
  static const std::vector<Binding<P>> kB{
      field("ts_s", &P::ts_s),
      substeps_field<P>(),
      field("p0", &P::p0),
      field("y0", &P::y0),
      field("ydot0", &P::ydot0),
      field("noise_y", &P::noise_y),
      seed_field<P>(),
  };
  return kB;
}
const std::vector<std::string> kLpvProfileNames{"p_profile_lo", "p_profile_hi",
                                                "p_profile_period_s", "p_profile_phase_rad"};

const std::vector<Binding<Cstr::Params>>& cstr_bindings() {
  using P = Cstr::Params;
  static const std::vector<Binding<P>> kB{
      field("ts_s", &P::ts_s),
      substeps_field<P>(),
      field("x1_0", &P::x1_0),
      field("x2_0", &P::x2_0),
      field("u_min", &P::u_min),
      field("u_max", &P::u_max),
      field("noise_y", &P::noise_y),
      seed_field<P>(),
  };
  return kB;
}

double get_or(const ParamMap& m, std::string_view name, double fallback) {
  const auto it = m.find(name);
  return it == m.end() ? fallback : it->second;
}

template <class P>
std::vector<std::string> names_of(const std::vector<Binding<P>>& b,
                                  const std::vector<std::string>& extra = {}) {
  std::vector<std::string> out;
  for (const auto& x : b) out.push_back(x.name);
  out.insert(out.end(), extra.begin(), extra.end());
  std::sort(out.begin(), out.end());
  return out;
}

[[noreturn]] void unknown_kind(std::string_view kind) {
  std::string allowed;
  for (const auto& k : plant_kinds()) allowed += (allowed.empty() ? "" : ", ") + k;
  throw std::invalid_argument("kind must be one of " + allowed + " (got \"" + std::string(kind) +
                              "\")");
}

std::unique_ptr<Plant> make_ups(const ParamMap& params) {
  UpsInverter::Params p;
  apply("ups", params, ups_bindings(), kUpsLoadNames, p);
  const double initial_s = get_or(params, "load_admittance_s", 0.0);
  const bool has_step = params.count("load_step_at_s") > 0;
  if (!has_step) {
    for (const char* dependent : {"load_step_admittance_s", "load_restore_at_s"}) {
      if (params.count(dependent) > 0) {
        throw std::invalid_argument(std::string(dependent) + " needs load_step_at_s");
      }
    }
    p.load = LoadStepSchedule(initial_s);
  } else {
    const double at_s = params.find("load_step_at_s")->second;
    detail::require_non_negative("load_step_at_s", at_s);
    detail::require_positive("fs_hz", p.fs_hz);
    const double stepped_s = get_or(params, "load_step_admittance_s", 0.2);
    // checked here so that the message names the key the user wrote, not load_steps[0]
    detail::require_non_negative("load_step_admittance_s", stepped_s);
    detail::require_non_negative("load_admittance_s", initial_s);
    std::vector<LoadStep> steps{{LoadStepSchedule::sample_of_time(at_s, p.fs_hz), stepped_s}};
    if (const auto it = params.find("load_restore_at_s"); it != params.end()) {
      detail::require_finite("load_restore_at_s", it->second);
      if (!(it->second > at_s)) {
        detail::require_less("load_step_at_s", at_s, "load_restore_at_s", it->second);
      }
      steps.push_back({LoadStepSchedule::sample_of_time(it->second, p.fs_hz), initial_s});
    }
    p.load = LoadStepSchedule(initial_s, std::move(steps));
  }
  return std::make_unique<UpsInverter>(p);
}

std::unique_ptr<Plant> make_lpv(const ParamMap& params) {
  LpvPlant::Params p;
  apply("lpv", params, lpv_bindings(), kLpvProfileNames, p);
  const bool profile = std::any_of(kLpvProfileNames.begin(), kLpvProfileNames.end(),
                                   [&](const std::string& n) { return params.count(n) > 0; });
  if (profile) {
    const double lo = get_or(params, "p_profile_lo", 0.4);
    const double hi = get_or(params, "p_profile_hi", 1.6);
    const double period_s = get_or(params, "p_profile_period_s", 90.0);
    const double phase_rad = get_or(params, "p_profile_phase_rad", 0.0);
    // checked here so that the messages name the keys the user wrote
    detail::require_finite("p_profile_lo", lo);
    detail::require_finite("p_profile_hi", hi);
    if (lo > hi) detail::require_less_equal("p_profile_lo", lo, "p_profile_hi", hi);
    detail::require_positive("p_profile_period_s", period_s);
    detail::require_finite("p_profile_phase_rad", phase_rad);
    detail::require_positive("ts_s", p.ts_s);
    p.p_profile = SinusoidProfile(lo, hi, period_s, p.ts_s, phase_rad);
  }
  return std::make_unique<LpvPlant>(p);
}

}  // namespace

const std::vector<std::string>& plant_kinds() {
  static const std::vector<std::string> kKinds{"cstr", "lpv", "quadcopter", "ups"};
  return kKinds;
}

const std::vector<std::string>& parameter_names(std::string_view kind) {
  static const std::vector<std::string> kQuad = names_of(quad_bindings());
  static const std::vector<std::string> kUps = names_of(ups_bindings(), kUpsLoadNames);
  static const std::vector<std::string> kLpv = names_of(lpv_bindings(), kLpvProfileNames);
  static const std::vector<std::string> kCstr = names_of(cstr_bindings());
  if (kind == "quadcopter") return kQuad;
  if (kind == "ups") return kUps;
  if (kind == "lpv") return kLpv;
  if (kind == "cstr") return kCstr;
  unknown_kind(kind);
}

std::unique_ptr<Plant> make_plant(std::string_view kind, const ParamMap& params) {
  if (kind == "quadcopter") {
    QuadRollAxis::Params p;
    apply(kind, params, quad_bindings(), {}, p);
    return std::make_unique<QuadRollAxis>(p);
  }
  if (kind == "ups") return make_ups(params);
  if (kind == "lpv") return make_lpv(params);
  if (kind == "cstr") {
    Cstr::Params p;
    apply(kind, params, cstr_bindings(), {}, p);
    return std::make_unique<Cstr>(p);
  }
  unknown_kind(kind);
}

void PlantHost::check_key(const PlantKey& key) {
  if (key.asset_id.empty()) throw std::invalid_argument("asset_id must be non-empty");
  if (key.plant_id.empty()) throw std::invalid_argument("plant_id must be non-empty");
}

Plant& PlantHost::add(const PlantSpec& spec) {
  const PlantKey key{spec.asset_id, spec.plant_id};
  check_key(key);
  const std::string where = "plant " + spec.asset_id + "/" + spec.plant_id;
  if (plants_.count(key) > 0) throw std::invalid_argument(where + " already exists");
  std::unique_ptr<Plant> plant;
  try {
    plant = make_plant(spec.kind, spec.params);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(where + ": " + e.what());
  }
  Plant& ref = *plant;
  plants_.emplace(key, Entry{spec.kind, std::move(plant)});
  return ref;
}

Plant& PlantHost::add(const PlantKey& key, std::unique_ptr<Plant> plant) {
  check_key(key);
  const std::string where = "plant " + key.asset_id + "/" + key.plant_id;
  if (!plant) throw std::invalid_argument(where + ": plant must be non-null");
  if (plants_.count(key) > 0) throw std::invalid_argument(where + " already exists");
  Plant& ref = *plant;
  plants_.emplace(key, Entry{"", std::move(plant)});
  return ref;
}

void PlantHost::add_all(const std::vector<PlantSpec>& specs) {
  PlantHost staged;
  for (const auto& s : specs) {
    // a key already in this host is a duplicate too
    if (find(s.asset_id, s.plant_id) != nullptr) {
      throw std::invalid_argument("plant " + s.asset_id + "/" + s.plant_id + " already exists");
    }
    staged.add(s);
  }
  for (auto& [key, entry] : staged.plants_) plants_.emplace(key, std::move(entry));
}

Plant* PlantHost::find(std::string_view asset_id, std::string_view plant_id) {
  const auto it = plants_.find(PlantKey{std::string(asset_id), std::string(plant_id)});
  return it == plants_.end() ? nullptr : it->second.plant.get();
}

const Plant* PlantHost::find(std::string_view asset_id, std::string_view plant_id) const {
  const auto it = plants_.find(PlantKey{std::string(asset_id), std::string(plant_id)});
  return it == plants_.end() ? nullptr : it->second.plant.get();
}

std::string PlantHost::kind_of(std::string_view asset_id, std::string_view plant_id) const {
  const auto it = plants_.find(PlantKey{std::string(asset_id), std::string(plant_id)});
  return it == plants_.end() ? std::string() : it->second.kind;
}

bool PlantHost::remove(std::string_view asset_id, std::string_view plant_id) {
  return plants_.erase(PlantKey{std::string(asset_id), std::string(plant_id)}) > 0;
}

std::vector<PlantKey> PlantHost::keys() const {
  std::vector<PlantKey> out;
  out.reserve(plants_.size());
  for (const auto& [key, entry] : plants_) out.push_back(key);
  return out;
}

void PlantHost::reset_all() {
  for (auto& [key, entry] : plants_) entry.plant->reset();
}

}  // namespace sintonia::plantsim
