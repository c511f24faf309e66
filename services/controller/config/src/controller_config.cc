#include "sintonia/controller/controller_config.h"

#include <cmath>
#include <map>
#include <numbers>
#include <set>
#include <sstream>
#include <stdexcept>

#include "sintonia/controller/gain_book.h"

namespace sintonia::controller {
namespace {

std::vector<std::vector<double>> parse_basis(const fleet::Section& s, const std::string& key) {
  // "1 0 ; 0 1": one polynomial per gain, separated by ';'.
  std::vector<std::vector<double>> out;
  std::stringstream in(s.text(key));
  std::string part;
  while (std::getline(in, part, ';')) {
    std::vector<double> poly;
    std::istringstream words(part);
    std::string w;
    while (words >> w) {
      char* end = nullptr;
      const double v = std::strtod(w.c_str(), &end);
      if (end != w.c_str() + w.size() || !std::isfinite(v)) throw s.error(key, "must be numbers (got \"" + w + "\")");
      poly.push_back(v);
    }
    if (poly.empty()) throw s.error(key, "has an empty polynomial (polynomials are separated by ';')");
    out.push_back(std::move(poly));
  }
  return out;
}

LevelConfig level_from(const fleet::Section& s, const std::string& asset_id, const std::string& loop_id) {
  LevelConfig l;
  l.loop_id = loop_id;
  LoopSpec& spec = l.hosted.spec;
  spec.loop_id = core_loop_id(asset_id, loop_id);
  try {
    spec.controller_class = controller_class_from_name(s.text("structure"));
  } catch (const std::invalid_argument& e) {
    throw s.error("structure", std::string(e.what()));
  }
  spec.ts_s = s.number("ts_s");
  spec.gain_names = s.words("gains");
  l.hosted.initial_values = s.numbers("initial");
  const auto lo = s.numbers("min");
  const auto hi = s.numbers("max");
  if (l.hosted.initial_values.size() != spec.gain_names.size()) {
    throw s.error("initial", "needs one value per name in 'gains' (" + std::to_string(spec.gain_names.size()) + ")");
  }
  if (lo.size() != spec.gain_names.size()) throw s.error("min", "needs one bound per gain");
  if (hi.size() != spec.gain_names.size()) throw s.error("max", "needs one bound per gain");
  for (std::size_t i = 0; i < lo.size(); ++i) spec.bounds.push_back({lo[i], hi[i]});
  spec.u_min = s.number_or("u_min", spec.u_min);
  spec.u_max = s.number_or("u_max", spec.u_max);
  spec.resonant_f0_hz = s.number_or("resonant_f0_hz", spec.resonant_f0_hz);
  spec.resonant_num_poles = static_cast<int>(s.integer_or("resonant_num_poles", spec.resonant_num_poles, 2, 4));
  if (s.has("linear_tf_den")) spec.linear_tf_den = s.numbers("linear_tf_den");
  if (s.has("linear_tf_basis")) spec.linear_tf_basis = parse_basis(s, "linear_tf_basis");
  spec.lpv_degree = static_cast<int>(s.integer_or("lpv_degree", spec.lpv_degree, 0, 8));
  l.measure_index = static_cast<int>(s.integer_or("measure", 0, 0, 63));
  l.schedule_index = static_cast<int>(s.integer_or("schedule", -1, -1, 63));
  l.hosted.experiment_bounds.max_amplitude = s.number_or("experiment_max_amplitude", 1.0);
  if (!(l.hosted.experiment_bounds.max_amplitude > 0.0)) throw s.error("experiment_max_amplitude", "must be > 0");
  l.hosted.experiment_bounds.max_duration_s = s.number_or("experiment_max_duration_s", 60.0);
  if (!(l.hosted.experiment_bounds.max_duration_s > 0.0)) throw s.error("experiment_max_duration_s", "must be > 0");
  if (s.has("allowed_requesters")) {
    // Anyone must be said: an empty list is more likely a mistake than a choice.
    const auto who = s.words("allowed_requesters");
    if (who.empty()) throw s.error("allowed_requesters", "is empty: list the requesters, or write * for anyone");
    if (who != std::vector<std::string>{"*"}) l.hosted.allowed_requesters = who;
  }
  s.reject_unused();
  try {
    GainBook check(spec, l.hosted.initial_values);  // validates the spec and the initial set
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    std::string key = "structure";
    for (const auto& entry : s.entries()) {
      if (what.rfind(entry.key, 0) == 0) key = entry.key;
    }
    if (what.find("bound") != std::string::npos || what.find("range") != std::string::npos) {
      if (key == "structure") key = "initial";
    }
    throw s.error(key, what);
  }
  return l;
}

}  // namespace

double ReferenceConfig::value(std::int64_t k, double ts_s) const noexcept {
  const double t = static_cast<double>(k) * ts_s;
  switch (kind) {
    case Kind::kConstant: return offset;
    case Kind::kSquare: {
      const double phase = std::fmod(t, period_s);
      return offset + (phase < 0.5 * period_s ? amplitude : -amplitude);
    }
    case Kind::kSine: return offset + amplitude * std::sin(2.0 * std::numbers::pi * t / period_s);
  }
  return offset;
}

std::vector<AssetConfig> controller_assets_from(const fleet::FleetFile& file) {
  std::map<std::string, const fleet::Section*> loops;
  for (const fleet::Section* s : file.of_type("loop")) {
    if (s->ids().size() != 2) throw s->error("loop", "a loop section names its asset and loop: [loop <asset> <loop>]");
    const std::string key = s->ids()[0] + "/" + s->ids()[1];
    if (loops.count(key)) throw s->error("loop", "the loop is declared twice");
    loops[key] = s;
  }
  std::set<std::string> used_loops;
  std::vector<AssetConfig> assets;
  for (const fleet::Section* s : file.of_type("asset")) {
    if (s->ids().size() != 1) throw s->error("asset", "an asset section names one asset: [asset <asset>]");
    AssetConfig a;
    a.asset_id = s->ids()[0];
    const std::string kind = s->text_or("reference", "constant");
    if (kind == "constant") a.reference.kind = ReferenceConfig::Kind::kConstant;
    else if (kind == "square") a.reference.kind = ReferenceConfig::Kind::kSquare;
    else if (kind == "sine") a.reference.kind = ReferenceConfig::Kind::kSine;
    else throw s->error("reference", "must be constant, square or sine (got \"" + kind + "\")");
    a.reference.offset = s->number_or("reference_offset", 0.0);
    a.reference.amplitude = s->number_or("reference_amplitude", 0.0);
    a.reference.period_s = s->number_or("reference_period_s", 1.0);
    if (!(a.reference.period_s > 0)) throw s->error("reference_period_s", "must be > 0");
    a.num_inputs = static_cast<int>(s->integer_or("inputs", 1, 1, 64));
    a.control_input = static_cast<int>(s->integer_or("control_input", 0, 0, a.num_inputs - 1));
    a.load_input = static_cast<int>(s->integer_or("load_input", -1, -1, a.num_inputs - 1));
    if (a.load_input >= 0 && a.load_input == a.control_input)
      throw s->error("load_input", "must differ from control_input (" + std::to_string(a.control_input) + ")");
    a.load_measure = static_cast<int>(s->integer_or("load_measure", 0, 0, 1023));
    a.batch = static_cast<int>(s->integer_or("batch", 100, 1, 10000));
    const auto levels = s->words("levels");
    if (levels.empty()) throw s->error("levels", "must name at least one loop");
    for (const auto& id : levels) {
      auto it = loops.find(a.asset_id + "/" + id);
      if (it == loops.end()) throw s->error("levels", "names loop '" + id + "' without a [loop " + a.asset_id + " " + id + "] section");
      if (used_loops.count(it->first)) throw s->error("levels", "names loop '" + id + "' twice");
      used_loops.insert(it->first);
      a.levels.push_back(level_from(*it->second, a.asset_id, id));
    }
    const std::string cascade = s->text_or("cascade", "chain");
    if (cascade == "quad_roll") {
      a.quad_roll = true;
      if (a.levels.size() != 3) throw s->error("levels", "cascade = quad_roll needs three levels: velocity angle rate (outermost first)");
      for (const auto& l : a.levels) {
        if (l.schedule_index >= 0) throw s->error("cascade", "quad_roll levels take no schedule (loop '" + l.loop_id + "' has one)");
      }
      const std::string mode = s->text_or("mode", "position");
      if (mode == "rate") a.initial_mode = FlightMode::kRate;
      else if (mode == "stabilized") a.initial_mode = FlightMode::kStabilized;
      else if (mode == "position") a.initial_mode = FlightMode::kPosition;
      else throw s->error("mode", "must be rate, stabilized or position (got \"" + mode + "\")");
    } else if (cascade != "chain") {
      throw s->error("cascade", "must be chain or quad_roll (got \"" + cascade + "\")");
    } else if (s->has("mode")) {
      throw s->error("mode", "is only for cascade = quad_roll");
    }
    s->reject_unused();
    assets.push_back(std::move(a));
  }
  for (const auto& [key, s] : loops) {
    if (!used_loops.count(key)) throw s->error("loop", "is not in the 'levels' of an [asset " + s->ids()[0] + "] section");
  }
  if (assets.empty()) throw fleet::ConfigError(file.path + ": no [asset <asset>] section");
  return assets;
}

}  // namespace sintonia::controller
