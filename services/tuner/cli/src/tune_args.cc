#include "sintonia/tuner/tune_args.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "sintonia/cli_args/cli_args.h"
#include "sintonia/config/config_file.h"
#include "sintonia/gain_text/gain_text.h"
#include "sintonia/json/json.h"
#include "sintonia/text/text.h"
#include "sintonia/vrft/design.h"
#include "sintonia/vrft/limits.h"

namespace sintonia::tuner::cli {
namespace {

// The summary's numbers to 10 significant digits.
std::string num(double v) { return text::num(v, 10); }

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

// Wire enum names without their prefix, lower case: METHOD_IV -> iv.
template <class E>
std::string enum_value(E e, std::string_view prefix) {
  const auto& names = wire::EnumInfo<E>::kNames;
  const auto i = static_cast<std::size_t>(e);
  if (i >= names.size()) return "?";
  return lower(names[i].substr(prefix.size()));
}

// The flag's values, "a|b|c", for --help.
template <class E>
std::string choices(std::string_view prefix) {
  std::string out;
  for (const auto& name : wire::EnumInfo<E>::kNames) out += (out.empty() ? "" : "|") + lower(name.substr(prefix.size()));
  return out;
}

template <class E>
E parse_enum(const std::string& flag, const std::string& value, std::string_view prefix) {
  const auto& names = wire::EnumInfo<E>::kNames;
  std::string allowed;
  for (std::size_t i = 0; i < names.size(); ++i) {
    const std::string v = lower(names[i].substr(prefix.size()));
    if (v == value) return static_cast<E>(i);
    allowed += (i == 0 ? "" : i + 1 == names.size() ? " or " : ", ") + v;
  }
  throw std::invalid_argument(flag + " must be " + allowed + " (got \"" + value + "\")");
}

using cli_args::number;

double parse_positive(const std::string& flag, const std::string& v) {
  const double x = number(flag, v);
  if (!(x > 0.0)) throw std::invalid_argument(flag + " must be > 0 (got " + v + ")");
  return x;
}

std::vector<std::string> split(const std::string& v) {
  std::vector<std::string> out;
  std::string cur;
  for (const char c : v) {
    if (c == ',' || std::isspace(static_cast<unsigned char>(c))) {
      if (!cur.empty()) out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  if (!cur.empty()) out.push_back(cur);
  return out;
}

std::vector<double> parse_list(const std::string& flag, const std::string& v) {
  std::vector<double> out;
  for (const auto& item : split(v)) out.push_back(number(flag, item));
  if (out.empty()) throw std::invalid_argument(flag + " needs at least one number");
  return out;
}

// A flag whose value `set` reads (and checks, throwing std::invalid_argument naming the flag).
void add(CLI::App& app, const std::string& flag, const std::string& type, const std::string& help,
         std::function<void(const std::string&)> set) {
  app.add_option_function<std::string>(flag, std::move(set), help)->type_name(type);
}

// The design fields that both the experiment (--NAME) and the guarded trial (--trial-NAME) take.
void add_design_flags(CLI::App& app, const std::string& prefix, wire::ExperimentDesign& d, const std::string& whose) {
  const auto f = [&prefix](const char* name) { return prefix + name; };
  add(app, f("excitation"), choices<wire::ExcitationKind>("EXC_"), whose + " excitation", [&d, flag = f("excitation")](const std::string& v) {
    d.excitation = parse_enum<wire::ExcitationKind>(flag, v, "EXC_");
  });
  add(app, f("amplitude"), "A", whose + " amplitude", [&d, flag = f("amplitude")](const std::string& v) { d.amplitude = number(flag, v); });
  add(app, f("offset"), "O", whose + " offset", [&d, flag = f("offset")](const std::string& v) { d.offset = number(flag, v); });
  add(app, f("duration-s"), "S", whose + " duration", [&d, flag = f("duration-s")](const std::string& v) {
    d.duration_s = parse_positive(flag, v);
  });
  add(app, f("period-s"), "S", whose + " period", [&d, flag = f("period-s")](const std::string& v) {
    d.period_s = parse_positive(flag, v);
  });
  add(app, f("levels"), "LIST", "steps, ref_steps: offset + amplitude * each level, held period-s",
      [&d, flag = f("levels")](const std::string& v) { d.levels = parse_list(flag, v); });
  add(app, f("output-limit"), "Y", whose + " output limit", [&d, flag = f("output-limit")](const std::string& v) {
    d.output_limit = number(flag, v);
  });
  add(app, f("max-saturation-s"), "S", whose + " saturation allowed", [&d, flag = f("max-saturation-s")](const std::string& v) {
    d.max_saturation_s = number(flag, v);
  });
  add(app, f("settle-s"), "S", "run the loop as it is this long before each trial (0; the\nquadcopter_cascade recipe uses 3 when 0)",
      [&d, flag = f("settle-s")](const std::string& v) { d.settle_s = number(flag, v); });
}

// "flag = value" lines to {"--flag", "value"}, in file order; --loop and --param may repeat.
std::vector<std::string> spec_flags(const std::string& path) {
  const config::ConfigFile f = config::read_config_file(path, config::Format{false, {"loop", "param"}});
  const config::Section& s = f.sections.front();
  std::vector<std::string> out;
  for (const config::Entry& e : s.entries()) {
    if (e.key == "spec") throw s.error(e.key, "a spec file cannot name another");
    if (e.key == "json") {
      if (s.boolean_or(e.key, false)) out.push_back("--json");
      continue;
    }
    out.push_back("--" + e.key);
    out.push_back(e.value);
  }
  return out;
}

// "v2 kp=0.8 ki=0.1".
std::string versioned_gains_text(const wire::GainSet& g) {
  return "v" + std::to_string(g.version) + (g.values.empty() ? "" : " " + gain_text::gains_text(g));
}

json::Json gains_json(const wire::GainSet& g) {
  json::Json values = json::Json::object();
  for (std::size_t i = 0; i < g.values.size(); ++i) values[gain_text::gain_name(g, i)] = g.values[i];
  return {{"version", g.version}, {"hash", text::hex(g.hash)}, {"values", std::move(values)}};
}

double number_or_nan(const json::Json& j, const char* key) {
  const json::Json& v = j.at(key);
  return v.is_null() ? std::numeric_limits<double>::quiet_NaN() : v.get<double>();
}

// Checked first: a float converted to an integer out of its range is undefined.
std::uint64_t unsigned_at(const json::Json& j, const char* key) {
  const json::Json& v = j.at(key);
  if (!v.is_number_unsigned()) throw std::invalid_argument(std::string(key) + " must be an unsigned integer");
  return v.get<std::uint64_t>();
}

wire::GainSet gains_from_json(const json::Json& j, const wire::JobResult& r) {
  wire::GainSet g;
  g.asset_id = r.asset_id;
  g.loop_id = r.loop_id;
  g.version = unsigned_at(j, "version");
  g.hash = std::stoull(j.at("hash").get<std::string>(), nullptr, 16);
  for (const auto& [name, value] : j.at("values").items()) {
    g.names.push_back(name);
    g.values.push_back(value.get<double>());
  }
  return g;
}

}  // namespace

TuneArgs parse_tune_args(std::vector<std::string> args, const std::string& default_job_id, const MoreFlags& more) {
  for (std::size_t i = 0; i + 1 < args.size(); ++i) {
    if (args[i] == "--spec") {
      std::vector<std::string> from_file = spec_flags(args[i + 1]);
      args.erase(args.begin() + static_cast<std::ptrdiff_t>(i), args.begin() + static_cast<std::ptrdiff_t>(i) + 2);
      args.insert(args.begin(), from_file.begin(), from_file.end());
      break;
    }
  }
  TuneArgs t;
  wire::TuningRequest& r = t.request;
  r.recipe = "generic";
  r.method = wire::TuningMethod::METHOD_STANDARD;
  r.filter = wire::FilterKind::FILTER_TD_ONE_MINUS_TD;
  r.policy = wire::ApplyPolicy::APPLY_LOG_ONLY;
  r.experiment.excitation = wire::ExcitationKind::EXC_PULSE_TRAIN;
  r.experiment.amplitude = 1.0;
  r.experiment_timeout_s = 60.0;
  r.job_timeout_s = 600.0;
  bool have_class = false, have_reference = false, have_wait = false, have_filter = false;

  CLI::App app("Runs a tuning job on a live loop through the tuner daemon and follows it to its result.",
               "sintonia tune");
  cli_args::describe(app, "sintonia-tune", "--asset ID --loop ID[,ID] --reference KIND [options] [transport flags]",
                     "--trial-*: the guarded trial (generic, lpv); default: from the experiment (its limits and\n"
                     "settle time also where the trial gives none).\n"
                     "exit: 0 done, 1 rejected/failed/aborted/rolled back, 2 usage, 3 timeout\n");
  // Read before the parse (above); declared for --help and the completion words.
  add(app, "--spec", "FILE", "\"flag = value\" lines; the command line overrides them", [](const std::string&) {});
  app.add_option("--asset", r.asset_id, "the asset")->type_name("ID");
  app.add_option_function<std::vector<std::string>>(
         "--loop",
         [&r](const std::vector<std::string>& values) {
           for (const auto& v : values)
             for (auto& l : split(v)) r.loop_ids.push_back(l);
         },
         "the loop(s), repeatable")
      ->type_name("ID[,ID]")
      ->allow_extra_args(false)
      ->take_all();
  add(app, "--recipe", "generic|quadcopter_cascade|ups|lpv", "the recipe (generic)", [&r](const std::string& v) {
    if (v != "generic" && v != "quadcopter_cascade" && v != "ups" && v != "lpv") {
      throw std::invalid_argument("--recipe must be generic, quadcopter_cascade, ups or lpv (got \"" + v + "\")");
    }
    r.recipe = v;
  });
  add(app, "--method", choices<wire::TuningMethod>("METHOD_"), "the VRFT method (standard)",
      [&r](const std::string& v) { r.method = parse_enum<wire::TuningMethod>("--method", v, "METHOD_"); });
  add(app, "--class", choices<wire::ControllerClass>("CTRL_"), "the controller class (required for generic, lpv)",
      [&](const std::string& v) {
        r.controller_class = parse_enum<wire::ControllerClass>("--class", v, "CTRL_");
        have_class = true;
      });
  add(app, "--reference", choices<wire::ReferenceModelKind>("REF_"), "the reference model Td(z) (required)",
      [&](const std::string& v) {
        r.reference_model.kind = parse_enum<wire::ReferenceModelKind>("--reference", v, "REF_");
        have_reference = true;
      });
  add(app, "--num", "LIST", "explicit reference model Td(z) numerator, highest power first",
      [&r](const std::string& v) { r.reference_model.model.num = parse_list("--num", v); });
  add(app, "--den", "LIST", "explicit reference model Td(z) denominator", [&r](const std::string& v) {
    r.reference_model.model.den = parse_list("--den", v);
  });
  app.add_option_function<std::vector<std::string>>(
         "--param",
         [&r](const std::vector<std::string>& values) {
           for (const auto& v : values) {
             const auto eq = v.find('=');
             if (eq == std::string::npos || eq == 0)
               throw std::invalid_argument("--param must be NAME=VALUE (got \"" + v + "\")");
             r.reference_model.params.push_back({v.substr(0, eq), number("--param " + v.substr(0, eq), v.substr(eq + 1))});
           }
         },
         "designer parameter (repeatable), e.g. t_m_s=0.5")
      ->type_name("NAME=VALUE")
      ->allow_extra_args(false)
      ->take_all();
  add(app, "--filter", choices<wire::FilterKind>("FILTER_"),
      "the prefilter (the method's: td_squared_normalized for flexible,\ntd_squared for feedback, else td_one_minus_td)",
      [&](const std::string& v) {
        r.filter = parse_enum<wire::FilterKind>("--filter", v, "FILTER_");
        have_filter = true;
      });
  add(app, "--ar-order", "N", "spectral: the AR order of its spectra, 1.." + std::to_string(vrft::kMaxSpectralArOrder) + " (8)", [&r](const std::string& v) {
    const double n = number("--ar-order", v);
    if (n < 1 || n > vrft::kMaxSpectralArOrder || n != std::floor(n))
      throw std::invalid_argument("--ar-order must be an integer 1.." + std::to_string(vrft::kMaxSpectralArOrder) +
                                  " (got " + v + ")");
    r.spectral_ar_order = static_cast<std::int32_t>(n);
  });
  add(app, "--user-num", "LIST", "the user prefilter's numerator", [&r](const std::string& v) { r.user_filter.num = parse_list("--user-num", v); });
  add(app, "--user-den", "LIST", "the user prefilter's denominator", [&r](const std::string& v) { r.user_filter.den = parse_list("--user-den", v); });
  add_design_flags(app, "--", r.experiment, "the experiment's");
  add(app, "--tones-hz", "LIST", "multisine: the tones", [&r](const std::string& v) { r.experiment.tones_hz = parse_list("--tones-hz", v); });
  add(app, "--seed", "N", "the excitation's seed", [&r](const std::string& v) {
    const double n = number("--seed", v);
    if (n < 0 || n > 4294967295.0 || n != std::floor(n)) {
      throw std::invalid_argument("--seed must be an integer 0..4294967295 (got " + v + ")");
    }
    r.experiment.seed = static_cast<std::uint32_t>(n);
  });
  add_design_flags(app, "--trial-", r.trial, "the guarded trial's");
  add(app, "--policy", "log|approve|guarded", "what to do with the candidate (log)", [&r](const std::string& v) {
    if (v == "log") r.policy = wire::ApplyPolicy::APPLY_LOG_ONLY;
    else if (v == "approve") r.policy = wire::ApplyPolicy::APPLY_ON_APPROVAL;
    else if (v == "guarded") r.policy = wire::ApplyPolicy::APPLY_GUARDED_TRIAL;
    else throw std::invalid_argument("--policy must be log, approve or guarded (got \"" + v + "\")");
  });
  add(app, "--experiment-timeout-s", "S", "(60)", [&r](const std::string& v) { r.experiment_timeout_s = parse_positive("--experiment-timeout-s", v); });
  add(app, "--job-timeout-s", "S", "(600)", [&r](const std::string& v) { r.job_timeout_s = parse_positive("--job-timeout-s", v); });
  app.add_option("--job-id", r.job_id, "the job's id (default: job-<ms>-<pid>)")->type_name("ID");
  add(app, "--wait-s", "S", "wait this long for the result (job timeout + 30)", [&](const std::string& v) {
    t.wait_s = parse_positive("--wait-s", v);
    have_wait = true;
  });
  add(app, "--discovery-s", "S", "wait this long for a tuner to be discovered (10; longer over a slow network)",
      [&t](const std::string& v) { t.discovery_s = parse_positive("--discovery-s", v); });
  app.add_flag("--json", t.json, "print the result as JSON");
  if (more) more(app);
  std::ostringstream printed;
  if (cli_args::parse(app, args, cli_args::kFlagWording, printed) == cli_args::Parsed::kPrinted) {
    t.help = printed.str();
    return t;
  }
  if (r.asset_id.empty()) throw std::invalid_argument("--asset ID is required");
  if (r.loop_ids.empty()) throw std::invalid_argument("--loop ID is required");
  if (!have_reference) throw std::invalid_argument("--reference KIND is required");
  if (!have_class && (r.recipe == "generic" || r.recipe == "lpv")) {
    throw std::invalid_argument("--class is required with --recipe " + r.recipe);
  }
  if (r.reference_model.kind == wire::ReferenceModelKind::REF_EXPLICIT &&
      (r.reference_model.model.num.empty() || r.reference_model.model.den.empty())) {
    throw std::invalid_argument("--reference explicit needs --num LIST and --den LIST");
  }
  if (!have_filter) {  // the method's own default, by its word (the same in the wire enums and the core)
    const auto method = vrft::method_from_string(enum_value(r.method, "METHOD_"));
    if (method) r.filter = parse_enum<wire::FilterKind>("--filter", vrft::to_string(vrft::default_prefilter(*method)), "FILTER_");
  }
  if (r.job_id.empty()) r.job_id = default_job_id;
  if (!have_wait) t.wait_s = r.job_timeout_s + 30.0;
  return t;
}

JobArgs parse_job_args(std::vector<std::string> args, bool needs_job, const std::string& command,
                       const MoreFlags& more) {
  JobArgs j;
  if (command == "jobs") j.wait_s = 2.0;
  CLI::App app("", "sintonia " + command);
  cli_args::describe(app, "sintonia-" + command,
                     std::string(needs_job ? "JOB " : "") + "[--wait-s S (" +
                         (command == "jobs" ? "2" : "30") + ")] [--json] [transport flags]");
  if (needs_job) app.add_option("JOB", j.job_id, "the job id");
  add(app, "--wait-s", "S", "seconds to wait", [&j](const std::string& v) { j.wait_s = parse_positive("--wait-s", v); });
  app.add_flag("--json", j.json, "print JSON");
  if (more) more(app);
  std::ostringstream printed;
  if (cli_args::parse(app, args, cli_args::kFlagWording, printed) == cli_args::Parsed::kPrinted) {
    j.help = printed.str();
    return j;
  }
  if (needs_job && j.job_id.empty()) throw std::invalid_argument("JOB (the job id) is required");
  return j;
}

std::string progress_bar(double pct, int width) {
  if (!std::isfinite(pct)) pct = 0.0;
  pct = std::min(100.0, std::max(0.0, pct));
  const int filled = static_cast<int>(std::lround(pct / 100.0 * width));
  char tail[8];
  std::snprintf(tail, sizeof tail, " %3d%%", static_cast<int>(std::lround(pct)));
  return "[" + std::string(static_cast<std::size_t>(filled), '#') +
         std::string(static_cast<std::size_t>(width - filled), '.') + "]" + tail;
}

std::string phase_text(wire::JobPhase p) { return std::string(wire::EnumInfo<wire::JobPhase>::kNames.at(static_cast<std::size_t>(p))); }
std::string status_text(wire::ReplyStatus s) {
  return std::string(wire::EnumInfo<wire::ReplyStatus>::kNames.at(static_cast<std::size_t>(s)));
}

std::string status_line(const wire::JobStatus& s) {
  char pct[16];
  std::snprintf(pct, sizeof pct, "%.0f%%", std::isfinite(s.progress_pct) ? s.progress_pct : 0.0);
  std::string line = "job " + s.job_id + " " + s.asset_id + "/" + s.loop_id + " " + phase_text(s.phase) + " " + pct;
  if (!s.message.empty()) line += " " + s.message;
  return line;
}

bool is_final(wire::JobPhase p) {
  return p == wire::JobPhase::PHASE_DONE || p == wire::JobPhase::PHASE_FAILED || p == wire::JobPhase::PHASE_ABORTED ||
         p == wire::JobPhase::PHASE_ROLLED_BACK;
}

int exit_code_of(wire::JobPhase p) {
  if (p == wire::JobPhase::PHASE_DONE) return 0;
  return is_final(p) ? 1 : -1;
}

std::string result_text(const wire::JobResult& r) {
  std::ostringstream o;
  o << "job " << r.job_id << " " << r.asset_id << "/" << r.loop_id << ": " << phase_text(r.final_phase) << "\n";
  if (!r.reason.empty()) o << "  reason: " << r.reason << "\n";
  o << "  gains: " << versioned_gains_text(r.old_gains) << " -> " << versioned_gains_text(r.new_gains) << "\n";
  o << "  J_MR before " << num(r.jmr_before) << ", after " << num(r.jmr_after) << ", predicted "
    << num(r.jmr_predicted) << "; J_VR " << num(r.jvr) << "; condition number " << num(r.condition_number) << "\n";
  for (const auto& f : r.figures) o << "  " << f.name << " = " << num(f.value) << "\n";
  o << "  report: " << r.report_path << "\n";
  return o.str();
}

std::string result_json(const wire::JobResult& r) {
  json::Json figures = json::Json::object();
  for (const auto& f : r.figures) figures[f.name] = f.value;
  return json::dump({{"job_id", r.job_id}, {"asset_id", r.asset_id}, {"loop_id", r.loop_id},
                     {"final_phase", phase_text(r.final_phase)}, {"reason", r.reason},
                     {"old_gains", gains_json(r.old_gains)}, {"new_gains", gains_json(r.new_gains)},
                     {"jmr_before", r.jmr_before}, {"jmr_after", r.jmr_after}, {"jmr_predicted", r.jmr_predicted},
                     {"jvr", r.jvr}, {"condition_number", r.condition_number}, {"figures", std::move(figures)},
                     {"report_path", r.report_path}});
}

wire::JobResult result_from_json(const json::Json& j) {
  wire::JobResult r;
  const char* key = "";
  try {
    key = "job_id";
    r.job_id = j.at(key).get<std::string>();
    key = "asset_id";
    r.asset_id = j.at(key).get<std::string>();
    key = "loop_id";
    r.loop_id = j.at(key).get<std::string>();
    key = "final_phase";
    const std::string phase = j.at(key).get<std::string>();
    const auto& names = wire::EnumInfo<wire::JobPhase>::kNames;
    const auto found = std::find(names.begin(), names.end(), phase);
    if (found == names.end()) throw std::invalid_argument("not a JobPhase (got \"" + phase + "\")");
    r.final_phase = static_cast<wire::JobPhase>(found - names.begin());
    key = "reason";
    r.reason = j.at(key).get<std::string>();
    key = "old_gains";
    r.old_gains = gains_from_json(j.at(key), r);
    key = "new_gains";
    r.new_gains = gains_from_json(j.at(key), r);
    for (auto [k, into] : {std::pair{"jmr_before", &r.jmr_before}, std::pair{"jmr_after", &r.jmr_after},
                           std::pair{"jmr_predicted", &r.jmr_predicted}, std::pair{"jvr", &r.jvr},
                           std::pair{"condition_number", &r.condition_number}}) {
      key = k;
      *into = number_or_nan(j, key);
    }
    key = "figures";
    for (const auto& [name, value] : j.at(key).items())
      r.figures.push_back({name, value.is_null() ? std::numeric_limits<double>::quiet_NaN() : value.get<double>()});
    key = "report_path";
    r.report_path = j.at(key).get<std::string>();
  } catch (const json::Json::exception& e) {
    throw std::invalid_argument(std::string("result: \"") + key + "\" missing or mistyped (" + e.what() + ")");
  } catch (const std::logic_error& e) {  // std::stoull, the checks above
    throw std::invalid_argument(std::string("result: \"") + key + "\": " + e.what());
  }
  return r;
}

}  // namespace sintonia::tuner::cli
