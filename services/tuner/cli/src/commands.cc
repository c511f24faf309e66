#include "sintonia/tuner/commands.h"

#include <cmath>
#include <fstream>
#include <iomanip>
#include <limits>
#include <memory>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "sintonia/tuner/csv.h"
#include "sintonia/plantsim/cstr.h"
#include "sintonia/plantsim/cstr_experiments.h"
#include "sintonia/plantsim/lpv_plant.h"
#include "sintonia/plantsim/quad_roll_axis.h"
#include "sintonia/plantsim/ups_inverter.h"
#include "sintonia/vrft/closed_loop.h"
#include "sintonia/vrft/limits.h"
#include "sintonia/tuner/spec.h"
#include "sintonia/json/json.h"

namespace sintonia::tuner {
namespace {

struct UsageError : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

// --flag value parsing; flags may repeat (e.g. --data).
struct Args {
  std::vector<std::pair<std::string, std::string>> kv;
  std::vector<std::string> bools;
  bool has_bool(const std::string& f) const {
    for (const auto& b : bools)
      if (b == f) return true;
    return false;
  }
  std::vector<std::string> all(const std::string& f) const {
    std::vector<std::string> v;
    for (const auto& [k, val] : kv)
      if (k == f) v.push_back(val);
    return v;
  }
  std::string one(const std::string& f, const std::string& def = "") const {
    const auto v = all(f);
    if (v.size() > 1) throw UsageError(f + " given more than once");
    return v.empty() ? def : v[0];
  }
  double number(const std::string& f, double def) const {
    const std::string s = one(f);
    if (s.empty()) return def;
    char* end = nullptr;
    const double d = std::strtod(s.c_str(), &end);
    if (*end != '\0' || !std::isfinite(d)) throw UsageError(f + " must be a finite number (got '" + s + "')");
    return d;
  }
};

Args parse_args(const std::vector<std::string>& a, const std::vector<std::string>& with_value,
                const std::vector<std::string>& flags) {
  Args r;
  auto in = [](const std::vector<std::string>& v, const std::string& s) {
    for (const auto& x : v)
      if (x == s) return true;
    return false;
  };
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (in(flags, a[i])) {
      r.bools.push_back(a[i]);
    } else if (in(with_value, a[i])) {
      if (i + 1 >= a.size()) throw UsageError(a[i] + " needs a value");
      r.kv.emplace_back(a[i], a[i + 1]);
      ++i;
    } else {
      throw UsageError("unknown argument '" + a[i] + "' (see --help)");
    }
  }
  return r;
}

std::vector<double> parse_list(const std::string& s, const std::string& what) {
  std::string t = s;
  for (char& c : t)
    if (c == ',') c = ' ';
  std::istringstream is(t);
  std::vector<double> v;
  std::string tok;
  while (is >> tok) {
    char* end = nullptr;
    const double d = std::strtod(tok.c_str(), &end);
    if (*end != '\0' || !std::isfinite(d)) throw UsageError(what + ": '" + tok + "' is not a finite number");
    v.push_back(d);
  }
  if (v.empty()) throw UsageError(what + " must list at least one number");
  return v;
}

Spec load_spec(const Args& args) {
  const std::string path = args.one("--spec");
  if (path.empty()) throw UsageError("--spec FILE is required");
  std::ifstream f(path);
  if (!f) throw UsageError("cannot open spec file '" + path + "'");
  Spec s = Spec::parse(f, path);
  for (const auto& kv : args.all("--set")) {
    const auto eq = kv.find('=');
    if (eq == std::string::npos) throw UsageError("--set expects key=value (got '" + kv + "')");
    s.set(kv.substr(0, eq), kv.substr(eq + 1));
  }
  return s;
}

std::vector<vrft::Experiment> load_experiments(const Args& args, const DesignSetup& d) {
  const auto files = args.all("--data");
  const auto iv = args.all("--iv-data");
  if (files.empty()) throw UsageError("--data FILE is required (repeat it for several experiments)");
  if (d.design.method == vrft::Method::kIv && iv.size() != files.size())
    throw UsageError("method iv needs one --iv-data FILE per --data FILE (got " + std::to_string(iv.size()) + " for " +
                     std::to_string(files.size()) + ")");
  if (d.design.method != vrft::Method::kIv && !iv.empty()) throw UsageError("--iv-data is only used by method = iv");
  std::vector<vrft::Experiment> out;
  // The rows of the --data files together, and of the --iv-data files, at most kMaxDatasetSamples.
  std::size_t rows_left = vrft::kMaxDatasetSamples, iv_rows_left = vrft::kMaxDatasetSamples;
  for (std::size_t i = 0; i < files.size(); ++i) {
    const CsvTable t = read_csv(files[i], rows_left);
    vrft::Experiment e;
    e.name = files[i];
    e.u = t.column(d.col_u);
    e.y = t.column(d.col_y);
    if (d.design.method == vrft::Method::kLpv) e.p = t.column(d.col_p);
    if (d.design.method == vrft::Method::kJoint) e.i_l = t.column(d.col_i_l);
    if (t.has(d.col_r)) e.r = t.column(d.col_r);
    if (d.design.method == vrft::Method::kIv) {
      const CsvTable t2 = read_csv(iv[i], iv_rows_left);
      e.y2 = t2.column(d.col_y);
      iv_rows_left -= e.y2.size();
    }
    rows_left -= e.u.size();
    if (d.design.options.skip_initial_rows >= e.u.size())
      throw UsageError("spec: options.skip_initial_rows = " + std::to_string(d.design.options.skip_initial_rows) +
                       " skips every row of " + files[i] + " (" + std::to_string(e.u.size()) + " rows)");
    out.push_back(std::move(e));
  }
  return out;
}

std::string cplx(std::complex<double> z) {
  std::ostringstream os;
  os << std::setprecision(6) << z.real();
  if (z.imag() != 0.0) os << (z.imag() > 0 ? "+" : "-") << std::abs(z.imag()) << "j";
  return os.str();
}

void print_result(std::ostream& out, const DesignSetup& d, const vrft::VrftResult& r, bool json) {
  const auto& dg = r.diagnostics;
  if (json) {
    json::Json gains = json::Json::object();
    for (std::size_t i = 0; i < d.param_names.size() && static_cast<Eigen::Index>(i) < r.rho.size(); ++i)
      gains[d.param_names[i]] = r.rho(static_cast<Eigen::Index>(i));
    json::Json zeros = json::Json::array();
    for (const auto& z : dg.controller_zeros) zeros.push_back({z.real(), z.imag()});
    json::Json doc{{"status", vrft::to_string(r.status)}, {"reason", r.reason}, {"method", vrft::to_string(d.design.method)},
                   {"controller", d.controller_kind}, {"reference", d.design.td.to_string()}, {"gains", std::move(gains)},
                   {"gain_vector", std::vector<double>(r.rho.begin(), r.rho.end())}, {"k", r.k}};
    if (d.design.method == vrft::Method::kLpv) doc["schedule_range"] = {r.schedule_range.min, r.schedule_range.max};
    doc["diagnostics"] = {{"j_vr", dg.j_vr}, {"condition_number", dg.condition_number}, {"rank", dg.rank},
                          {"num_params", dg.num_params}, {"samples_used", dg.samples_used},
                          {"rows_dropped_per_experiment", dg.rows_dropped_per_experiment},
                          {"iv_condition_number", dg.iv_condition_number}, {"controller_zeros", std::move(zeros)}};
    doc["warnings"] = dg.warnings;
    out << json::dump(doc, 2) << "\n";
    return;
  }
  out << "method:      " << vrft::to_string(d.design.method) << "\ncontroller:  " << d.controller_kind << "\nreference:   " << d.td_description
      << "  Td = " << d.design.td.to_string() << (d.design.method == vrft::Method::kFlexible ? " (times k)" : "")
      << "\nprefilter:   " << vrft::to_string(d.design.prefilter.kind)
      << "\nstatus:      " << vrft::to_string(r.status) << (r.reason.empty() ? "" : " (" + r.reason + ")") << "\n";
  out << std::setprecision(10);
  if (r.rho.size() > 0) {
    out << "gains:\n";
    for (std::size_t i = 0; i < d.param_names.size() && static_cast<Eigen::Index>(i) < r.rho.size(); ++i)
      out << "  " << std::left << std::setw(14) << d.param_names[i] << " = " << r.rho(static_cast<Eigen::Index>(i)) << "\n";
  }
  if (std::isfinite(r.k)) out << "static gain k of Td(k, z): " << r.k << "\n";
  if (d.design.method == vrft::Method::kLpv) out << "schedule range of the data: [" << r.schedule_range.min << ", " << r.schedule_range.max << "]\n";
  out << std::setprecision(6) << "diagnostics:\n  J_VR = " << dg.j_vr << "\n  condition number = " << dg.condition_number
      << "\n  rank = " << dg.rank << " of " << dg.num_params << "\n  samples used = " << dg.samples_used
      << " (last " << dg.rows_dropped_per_experiment << " row(s) of each experiment dropped for reldeg)\n";
  if (std::isfinite(dg.iv_condition_number)) out << "  cond(Z^T Phi) = " << dg.iv_condition_number << "\n";
  if (dg.controller_zeros.size() > 0) {
    out << "  controller zeros:";
    for (Eigen::Index i = 0; i < dg.controller_zeros.size(); ++i) out << " " << cplx(dg.controller_zeros[i]);
    out << "\n";
  }
  if (dg.controller_poles.size() > 0) {
    out << "  controller poles:";
    for (Eigen::Index i = 0; i < dg.controller_poles.size(); ++i) out << " " << cplx(dg.controller_poles[i]);
    out << "\n";
  }
  for (const auto& w : dg.warnings) out << "warning: " << w << "\n";
}

const char* kDesignHelp =
    "usage: sintonia design --spec FILE --data FILE [--data FILE ...] [--iv-data FILE ...]\n"
    "                       [--set key=value ...] [--json]\n"
    "Reads CSV experiments (header names the columns, e.g. t,u,y[,p]) and a design spec, runs the VRFT\n"
    "method of the spec and prints the gains and diagnostics.\n"
    "  --spec FILE      design spec (key = value lines; see services/tuner/README.md)\n"
    "  --data FILE      one experiment; repeat for a multi-experiment design\n"
    "  --iv-data FILE   method iv: the second run (same input, independent noise) for each --data\n"
    "  --set key=value  override or add a spec key\n"
    "  --json           machine-readable output\n"
    "exit codes: 0 ok, 1 design failed/rejected, 2 usage or input error, 4 internal error\n";

const char* kEvaluateHelp =
    "usage: sintonia evaluate --spec FILE --plant NAME (--gains a,b,... | --data FILE ...) [options]\n"
    "Simulates the spec's controller class with the given (or freshly designed) gains in closed loop\n"
    "around a plantsim plant and reports J_MR = mean[(y - Td r)^2].\n"
    "  --plant quad_roll | lpv | cstr | ups\n"
    "  --gains LIST       controller gains (comma separated), in the order `design` prints them\n"
    "  --data FILE        design first from these experiments (as `design`), then evaluate\n"
    "  --k K              static gain k of Td(k, z) for flexible designs (default: designed k, else 1)\n"
    "  --loop rate|angle  quad_roll: the loop the controller closes (default rate);\n"
    "  --rate-gain G      quad_roll, loop angle: the P gain of the inner rate loop (required)\n"
    "  --k-il K           ups: inductor-current feedback gain (u = C(r - v) - K i_L), default 0;\n"
    "                     method joint takes K from its last gain instead (ups only)\n"
    "  --load-s Y         ups: resistive load admittance in S (default 0)\n"
    "  --amplitude A      reference amplitude (defaults: quad rate 1 rad/s, angle 0.2 rad, lpv 1,\n"
    "                     ups 127*sqrt(2) V)\n"
    "  --duration-s D     duration (defaults: quad 15 s, lpv 160 s, cstr 110 s, ups 0.1 s)\n"
    "  --set key=value    override a spec key;  --json  machine-readable output\n"
    "References: quad_roll: Fig. 7-style pulse train (widths 0.25, 0.5, 1, 2 s); lpv: +-1 square wave\n"
    "of period 20 s with p a 0.4..1.6 sinusoid of period 80 s; cstr: 0.1 -> 0.4 -> 0.1 in 0.06 steps of\n"
    "10 s from the equilibrium y = 0.1, u = 6.4 (the thesis's test); ups: sine at 60 Hz.\n"
    "exit codes: 0 ok, 1 design failed, 2 usage or input error, 3 closed loop diverged, 4 internal error\n";

// The samples `evaluate` simulates: --duration-s (default def_s) over the plant's ts_s, 1 to
// kMaxDatasetSamples.
std::size_t duration_samples(const Args& args, double def_s, double ts_s) {
  const double n = args.number("--duration-s", def_s) / ts_s;
  if (!(n >= 1.0 && n <= static_cast<double>(vrft::kMaxDatasetSamples))) {
    std::ostringstream os;
    os << "--duration-s: " << n << " samples at the plant's ts_s " << ts_s << ", must be 1 to "
       << vrft::kMaxDatasetSamples;
    throw UsageError(os.str());
  }
  return static_cast<std::size_t>(n);
}

std::vector<double> repeat_to(const std::vector<double>& pattern, std::size_t n) {
  std::vector<double> r(n);
  for (std::size_t k = 0; k < n; ++k) r[k] = pattern[k % pattern.size()];
  return r;
}

}  // namespace

int cmd_design(const std::vector<std::string>& argv, std::ostream& out, std::ostream& err) {
  try {
    const Args args = parse_args(argv, {"--spec", "--data", "--iv-data", "--set"}, {"--json", "--help", "-h"});
    if (args.has_bool("--help") || args.has_bool("-h")) {
      out << kDesignHelp;
      return kExitOk;
    }
    const Spec spec = load_spec(args);
    const DesignSetup d = make_setup(spec);
    spec.check_all_used();
    const auto exps = load_experiments(args, d);
    const vrft::VrftResult r = vrft::design(d.design, exps);
    print_result(out, d, r, args.has_bool("--json"));
    return r.ok() ? kExitOk : kExitDesignFailed;
  } catch (const std::invalid_argument& e) {
    err << "sintonia design: error: " << e.what() << "\n";
    return kExitUsage;
  } catch (const std::out_of_range& e) {
    err << "sintonia design: error: " << e.what() << "\n";
    return kExitUsage;
  } catch (const std::exception& e) {
    err << "sintonia design: internal error: " << e.what() << "\n";
    return kExitInternal;
  }
}

int cmd_evaluate(const std::vector<std::string>& argv, std::ostream& out, std::ostream& err) {
  try {
    const Args args = parse_args(argv,
                                 {"--spec", "--data", "--iv-data", "--set", "--plant", "--gains", "--k", "--loop",
                                  "--rate-gain", "--k-il", "--load-s", "--amplitude", "--duration-s"},
                                 {"--json", "--help", "-h"});
    if (args.has_bool("--help") || args.has_bool("-h")) {
      out << kEvaluateHelp;
      return kExitOk;
    }
    const Spec spec = load_spec(args);
    const DesignSetup d = make_setup(spec);
    spec.check_all_used();
    std::vector<double> gains;
    double k = 1.0;
    control::ScheduleRange range;
    if (!args.one("--gains").empty()) {
      gains = parse_list(args.one("--gains"), "--gains");
    } else if (!args.all("--data").empty()) {
      const vrft::VrftResult r = vrft::design(d.design, load_experiments(args, d));
      if (!r.ok()) {
        err << "sintonia evaluate: design failed: " << r.reason << "\n";
        return kExitDesignFailed;
      }
      gains.assign(r.rho.data(), r.rho.data() + r.rho.size());
      if (std::isfinite(r.k)) k = r.k;
      range = r.schedule_range;
    } else {
      throw UsageError("give --gains LIST or --data FILE");
    }
    const std::string plant_name = args.one("--plant");
    double k_il = args.number("--k-il", 0.0);
    if (d.design.method == vrft::Method::kJoint) {  // the gains are the voltage controller's, then K_iL
      if (plant_name != "ups")
        throw UsageError("method joint designs a UPS voltage controller and K_iL: evaluate it with --plant ups");
      if (!args.one("--k-il").empty()) throw UsageError("method joint designs K_iL (its last gain): drop --k-il");
      if (gains.size() != d.param_names.size())
        throw UsageError("gains must have " + std::to_string(d.param_names.size()) + " values for method joint (controller " +
                         d.controller_kind + ", then k_il) (got " + std::to_string(gains.size()) + ")");
      k_il = gains.back();
      gains.pop_back();
    }
    k = args.number("--k", k);
    auto controller = make_controller(d, gains, range);
    const signal::TransferFunction td = k * d.design.td;
    std::unique_ptr<plantsim::Plant> plant;
    std::vector<vrft::Loop> loops;
    vrft::SimulationOptions opt;
    std::vector<double> r;
    double y_offset = 0.0;
    std::size_t loop_index = 0;  // which loop's (r, y) enter J_MR
    std::unique_ptr<control::Controller> inner;
    if (plant_name == "quad_roll") {
      plant = std::make_unique<plantsim::QuadRollAxis>();
      const std::string loop = args.one("--loop", "rate");
      const std::size_t n = duration_samples(args, 15.0, plant->ts_s());
      if (loop == "rate") {
        r = repeat_to(vrft::pulse_train({0.25, 0.5, 1.0, 2.0}, args.number("--amplitude", 1.0), plant->ts_s()),
                      n);
        loops.push_back({controller.get(), 0, {}, {}, false});
      } else if (loop == "angle") {
        if (args.one("--rate-gain").empty()) throw UsageError("--loop angle needs --rate-gain G (the inner P gain)");
        inner = std::make_unique<control::PController>(args.number("--rate-gain", 0.0));
        r = repeat_to(vrft::pulse_train({0.25, 0.5, 1.0, 2.0}, args.number("--amplitude", 0.2), plant->ts_s()),
                      n);
        loops.push_back({controller.get(), 1, {}, {}, false});
        loops.push_back({inner.get(), 0, {}, {}, false});
      } else {
        throw UsageError("--loop must be rate or angle (got '" + loop + "')");
      }
    } else if (plant_name == "lpv") {
      plant = std::make_unique<plantsim::LpvPlant>();
      const std::size_t n = duration_samples(args, 160.0, plant->ts_s());
      const double a = args.number("--amplitude", 1.0);
      r.resize(n);
      std::vector<double> p(n);
      for (std::size_t i = 0; i < n; ++i) {
        const double t = static_cast<double>(i) * plant->ts_s();
        r[i] = (static_cast<long>(std::floor(t / 10.0)) % 2 == 0) ? a : -a;
        p[i] = 1.0 + 0.6 * std::sin(2.0 * std::numbers::pi * t / 80.0);
      }
      opt.exogenous_inputs[1] = p;
      loops.push_back({controller.get(), 0, std::size_t{1}, {}, false});
    } else if (plant_name == "cstr") {
      const std::vector<double> profile = plantsim::cstr_test_reference();
      const double u0 = plantsim::Cstr::equilibrium_input(profile.front());
      const Eigen::Vector2d x0 = plantsim::Cstr::equilibrium(u0);
      plantsim::Cstr::Params pp;
      pp.x1_0 = x0(0);
      pp.x2_0 = x0(1);
      plant = std::make_unique<plantsim::Cstr>(pp);
      const std::size_t n = duration_samples(args, 110.0, plant->ts_s());
      for (std::size_t i = 0; i < n; ++i) r.push_back(profile[std::min(profile.size() - 1, i)]);
      opt.input_offset = u0;
      y_offset = profile.front();
      loops.push_back({controller.get(), 0, std::size_t{0}, {}, false});
    } else if (plant_name == "ups") {
      plantsim::UpsInverter::Params pp;
      pp.load = plantsim::LoadStepSchedule(args.number("--load-s", 0.0));
      plant = std::make_unique<plantsim::UpsInverter>(pp);
      const std::size_t n = duration_samples(args, 0.1, plant->ts_s());
      const double a = args.number("--amplitude", 127.0 * std::sqrt(2.0));
      for (std::size_t i = 0; i < n; ++i)
        r.push_back(a * std::sin(2.0 * std::numbers::pi * 60.0 * static_cast<double>(i) * plant->ts_s()));
      loops.push_back({controller.get(), 0, {}, {}, false});
      inner = std::make_unique<control::FeedbackGain>(k_il);
      loops.push_back({inner.get(), 1, {}, {}, true});
    } else {
      throw UsageError("--plant must be quad_roll, lpv, cstr or ups (got '" + plant_name + "')");
    }
    const auto sim = vrft::simulate_closed_loop(*plant, loops, r, opt);
    const auto& tr = sim.loops[loop_index];
    double jmr = std::numeric_limits<double>::infinity();
    double umax = 0.0;
    for (double u : sim.loops.back().u) umax = std::max(umax, std::abs(u));
    if (!sim.diverged) {
      std::vector<double> rd(tr.r), yd(tr.y);
      for (auto& v : rd) v -= y_offset;
      for (auto& v : yd) v -= y_offset;
      jmr = vrft::j_mr(td, rd, yd);
    }
    if (args.has_bool("--json")) {
      json::Json doc{{"plant", plant_name}, {"j_mr", jmr}, {"samples", tr.y.size()}, {"diverged", sim.diverged},
                     {"max_abs_u", umax}, {"schedule_out_of_range", sim.schedule_out_of_range}, {"k", k}};
      if (plant_name == "ups") doc["k_il"] = k_il;
      out << json::dump(doc, 2) << "\n";
    } else {
      out << std::setprecision(6) << "plant:       " << plant_name << "\ncontroller:  " << d.controller_kind << " [";
      for (std::size_t i = 0; i < gains.size(); ++i) out << (i ? ", " : "") << gains[i];
      out << "]\n";
      if (plant_name == "ups") out << "K_iL:        " << k_il << "\n";
      out << "J_MR:        " << jmr << "\nsamples:     " << tr.y.size() << "\nmax |u|:     " << umax
          << "\ndiverged:    " << (sim.diverged ? "yes" : "no") << "\n";
      if (sim.schedule_out_of_range > 0)
        out << "warning: the schedule left the design data's range in " << sim.schedule_out_of_range
            << " samples (extrapolation)\n";
    }
    return sim.diverged ? kExitDiverged : kExitOk;
  } catch (const std::invalid_argument& e) {
    err << "sintonia evaluate: error: " << e.what() << "\n";
    return kExitUsage;
  } catch (const std::out_of_range& e) {
    err << "sintonia evaluate: error: " << e.what() << "\n";
    return kExitUsage;
  } catch (const std::exception& e) {
    err << "sintonia evaluate: internal error: " << e.what() << "\n";
    return kExitInternal;
  }
}

}  // namespace sintonia::tuner
