#include "sintonia/tuner/commands.h"

#include <cmath>
#include <fstream>
#include <iomanip>
#include <limits>
#include <memory>
#include <numbers>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "sintonia/cli_args/cli_args.h"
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

// The flags of design and evaluate (evaluate's own from plant on).
struct Flags {
  std::string spec;
  std::vector<std::string> data, iv_data, sets;
  bool json = false;
  std::string plant, gains, loop = "rate";
  std::optional<double> k, rate_gain, k_il, load_s, amplitude, duration_s;
};

// --spec, --data, --iv-data, --set, --json: both commands'. Each other flag at most once.
void add_design_flags(CLI::App& app, Flags& f) {
  app.option_defaults()->multi_option_policy(CLI::MultiOptionPolicy::Throw);
  app.add_option("--spec", f.spec, "design spec (key = value lines; see services/tuner/README.md)")->type_name("FILE");
  cli_args::add_repeated(app, "--data", f.data, "one experiment; repeat for a multi-experiment design")->type_name("FILE");
  cli_args::add_repeated(app, "--iv-data", f.iv_data, "method iv: the second run (same input, independent noise)\nfor each --data")
      ->type_name("FILE");
  cli_args::add_repeated(app, "--set", f.sets, "override or add a spec key")->type_name("key=value");
  app.add_flag("--json", f.json, "machine-readable output")->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
}

void add_evaluate_flags(CLI::App& app, Flags& f) {
  app.add_option("--plant", f.plant, "the plantsim plant")->type_name("quad_roll|lpv|cstr|ups");
  app.add_option("--gains", f.gains, "controller gains (comma separated), in the order `design` prints them")
      ->type_name("LIST");
  cli_args::add_number(app, "--k", f.k, "static gain k of Td(k, z) for flexible designs (default: designed k, else 1)")
      ->type_name("K");
  app.add_option("--loop", f.loop, "quad_roll: the loop the controller closes (default rate)")->type_name("rate|angle");
  cli_args::add_number(app, "--rate-gain", f.rate_gain, "quad_roll, loop angle: the P gain of the inner rate loop (required)")
      ->type_name("G");
  cli_args::add_number(app, "--k-il", f.k_il,
                       "ups: inductor-current feedback gain (u = C(r - v) - K i_L), default 0;\n"
                       "method joint takes K from its last gain instead (ups only)")
      ->type_name("K");
  cli_args::add_number(app, "--load-s", f.load_s, "ups: resistive load admittance in S (default 0)")->type_name("Y");
  cli_args::add_number(app, "--amplitude", f.amplitude,
                       "reference amplitude (defaults: quad rate 1 rad/s, angle 0.2 rad, lpv 1,\nups 127*sqrt(2) V)")
      ->type_name("A");
  cli_args::add_number(app, "--duration-s", f.duration_s,
                       "duration (defaults: quad 15 s, lpv 160 s, cstr 110 s, ups 0.1 s)")
      ->type_name("D");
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

Spec load_spec(const Flags& args) {
  const std::string& path = args.spec;
  if (path.empty()) throw UsageError("--spec FILE is required");
  std::ifstream f(path);
  if (!f) throw UsageError("cannot open spec file '" + path + "'");
  Spec s = Spec::parse(f, path);
  for (const auto& kv : args.sets) {
    const auto eq = kv.find('=');
    if (eq == std::string::npos) throw UsageError("--set expects key=value (got '" + kv + "')");
    s.set(kv.substr(0, eq), kv.substr(eq + 1));
  }
  return s;
}

std::vector<vrft::Experiment> load_experiments(const Flags& args, const DesignSetup& d) {
  const auto& files = args.data;
  const auto& iv = args.iv_data;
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

constexpr const char* kDesignSynopsis =
    "--spec FILE --data FILE [--data FILE ...] [--iv-data FILE ...]\n"
    "                       [--set key=value ...] [--json]";
constexpr const char* kDesignDescription =
    "Reads CSV experiments (header names the columns, e.g. t,u,y[,p]) and a design spec, runs the VRFT\n"
    "method of the spec and prints the gains and diagnostics.";
constexpr const char* kDesignFooter = "exit codes: 0 ok, 1 design failed/rejected, 2 usage or input error, 4 internal error\n";

constexpr const char* kEvaluateSynopsis = "--spec FILE --plant NAME (--gains a,b,... | --data FILE ...) [options]";
constexpr const char* kEvaluateDescription =
    "Simulates the spec's controller class with the given (or freshly designed) gains in closed loop\n"
    "around a plantsim plant and reports J_MR = mean[(y - Td r)^2]. --data: design first from these\n"
    "experiments (as `design`), then evaluate.";
constexpr const char* kEvaluateFooter =
    "References: quad_roll: Fig. 7-style pulse train (widths 0.25, 0.5, 1, 2 s); lpv: +-1 square wave\n"
    "of period 20 s with p a 0.4..1.6 sinusoid of period 80 s; cstr: 0.1 -> 0.4 -> 0.1 in 0.06 steps of\n"
    "10 s from the equilibrium y = 0.1, u = 6.4 (the thesis's test); ups: sine at 60 Hz.\n"
    "exit codes: 0 ok, 1 design failed, 2 usage or input error, 3 closed loop diverged, 4 internal error\n";

// The samples `evaluate` simulates: --duration-s (default def_s) over the plant's ts_s, 1 to
// kMaxDatasetSamples.
std::size_t duration_samples(const Flags& args, double def_s, double ts_s) {
  const double n = args.duration_s.value_or(def_s) / ts_s;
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
    Flags args;
    CLI::App app(kDesignDescription, "sintonia design");
    cli_args::describe(app, "sintonia-design", kDesignSynopsis, kDesignFooter);
    add_design_flags(app, args);
    if (cli_args::parse(app, argv, cli_args::kArgumentWording, out) == cli_args::Parsed::kPrinted) return kExitOk;
    const Spec spec = load_spec(args);
    const DesignSetup d = make_setup(spec);
    spec.check_all_used();
    const auto exps = load_experiments(args, d);
    const vrft::VrftResult r = vrft::design(d.design, exps);
    print_result(out, d, r, args.json);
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
    Flags args;
    CLI::App app(kEvaluateDescription, "sintonia evaluate");
    cli_args::describe(app, "sintonia-evaluate", kEvaluateSynopsis, kEvaluateFooter);
    add_design_flags(app, args);
    add_evaluate_flags(app, args);
    if (cli_args::parse(app, argv, cli_args::kArgumentWording, out) == cli_args::Parsed::kPrinted) return kExitOk;
    const Spec spec = load_spec(args);
    const DesignSetup d = make_setup(spec);
    spec.check_all_used();
    std::vector<double> gains;
    double k = 1.0;
    control::ScheduleRange range;
    if (!args.gains.empty()) {
      gains = parse_list(args.gains, "--gains");
    } else if (!args.data.empty()) {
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
    const std::string& plant_name = args.plant;
    double k_il = args.k_il.value_or(0.0);
    if (d.design.method == vrft::Method::kJoint) {  // the gains are the voltage controller's, then K_iL
      if (plant_name != "ups")
        throw UsageError("method joint designs a UPS voltage controller and K_iL: evaluate it with --plant ups");
      if (args.k_il) throw UsageError("method joint designs K_iL (its last gain): drop --k-il");
      if (gains.size() != d.param_names.size())
        throw UsageError("gains must have " + std::to_string(d.param_names.size()) + " values for method joint (controller " +
                         d.controller_kind + ", then k_il) (got " + std::to_string(gains.size()) + ")");
      k_il = gains.back();
      gains.pop_back();
    }
    k = args.k.value_or(k);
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
      const std::string& loop = args.loop;
      const std::size_t n = duration_samples(args, 15.0, plant->ts_s());
      if (loop == "rate") {
        r = repeat_to(vrft::pulse_train({0.25, 0.5, 1.0, 2.0}, args.amplitude.value_or(1.0), plant->ts_s()),
                      n);
        loops.push_back({controller.get(), 0, {}, {}, false});
      } else if (loop == "angle") {
        if (!args.rate_gain) throw UsageError("--loop angle needs --rate-gain G (the inner P gain)");
        inner = std::make_unique<control::PController>(*args.rate_gain);
        r = repeat_to(vrft::pulse_train({0.25, 0.5, 1.0, 2.0}, args.amplitude.value_or(0.2), plant->ts_s()),
                      n);
        loops.push_back({controller.get(), 1, {}, {}, false});
        loops.push_back({inner.get(), 0, {}, {}, false});
      } else {
        throw UsageError("--loop must be rate or angle (got '" + loop + "')");
      }
    } else if (plant_name == "lpv") {
      plant = std::make_unique<plantsim::LpvPlant>();
      const std::size_t n = duration_samples(args, 160.0, plant->ts_s());
      const double a = args.amplitude.value_or(1.0);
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
      pp.load = plantsim::LoadStepSchedule(args.load_s.value_or(0.0));
      plant = std::make_unique<plantsim::UpsInverter>(pp);
      const std::size_t n = duration_samples(args, 0.1, plant->ts_s());
      const double a = args.amplitude.value_or(127.0 * std::sqrt(2.0));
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
    if (args.json) {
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
