#include "sintonia/tuner/tune_args.h"

#include <cctype>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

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

double parse_number(const std::string& flag, const std::string& v) {
  std::size_t used = 0;
  double x = 0.0;
  try {
    x = std::stod(v, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != v.size() || v.empty() || !std::isfinite(x)) {
    throw std::invalid_argument(flag + " must be a finite number (got \"" + v + "\")");
  }
  return x;
}

double parse_positive(const std::string& flag, const std::string& v) {
  const double x = parse_number(flag, v);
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
  for (const auto& item : split(v)) out.push_back(parse_number(flag, item));
  if (out.empty()) throw std::invalid_argument(flag + " needs at least one number");
  return out;
}

// The design fields that both the experiment (--NAME) and the guarded trial (--trial-NAME) take;
// false when `name` is none of them. `flag` is the flag as given, for messages.
bool design_flag(const std::string& flag, const std::string& name, const std::string& v, wire::ExperimentDesign& d) {
  if (name == "excitation") d.excitation = parse_enum<wire::ExcitationKind>(flag, v, "EXC_");
  else if (name == "amplitude") d.amplitude = parse_number(flag, v);
  else if (name == "offset") d.offset = parse_number(flag, v);
  else if (name == "duration-s") d.duration_s = parse_positive(flag, v);
  else if (name == "period-s") d.period_s = parse_positive(flag, v);
  else if (name == "levels") d.levels = parse_list(flag, v);
  else if (name == "output-limit") d.output_limit = parse_number(flag, v);
  else if (name == "max-saturation-s") d.max_saturation_s = parse_number(flag, v);
  else if (name == "settle-s") d.settle_s = parse_number(flag, v);
  else return false;
  return true;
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

}  // namespace

TuneArgs parse_tune_args(std::vector<std::string> args, const std::string& default_job_id,
                         const std::string& default_requester) {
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
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--help" || a == "-h") {
      t.help = true;
      return t;
    }
    if (a == "--json") {
      t.json = true;
      continue;
    }
    if (a.rfind("--", 0) != 0) throw std::invalid_argument("unexpected argument \"" + a + "\"");
    if (i + 1 >= args.size()) throw std::invalid_argument(a + " needs a value");
    const std::string& v = args[++i];
    if (a == "--asset") {
      r.asset_id = v;
    } else if (a == "--loop") {
      for (auto& l : split(v)) r.loop_ids.push_back(l);
    } else if (a == "--recipe") {
      if (v != "generic" && v != "quadcopter_cascade" && v != "ups" && v != "lpv") {
        throw std::invalid_argument("--recipe must be generic, quadcopter_cascade, ups or lpv (got \"" + v + "\")");
      }
      r.recipe = v;
    } else if (a == "--method") {
      r.method = parse_enum<wire::TuningMethod>(a, v, "METHOD_");
    } else if (a == "--class") {
      r.controller_class = parse_enum<wire::ControllerClass>(a, v, "CTRL_");
      have_class = true;
    } else if (a == "--reference") {
      r.reference_model.kind = parse_enum<wire::ReferenceModelKind>(a, v, "REF_");
      have_reference = true;
    } else if (a == "--num") {
      r.reference_model.model.num = parse_list(a, v);
    } else if (a == "--den") {
      r.reference_model.model.den = parse_list(a, v);
    } else if (a == "--param") {
      const auto eq = v.find('=');
      if (eq == std::string::npos || eq == 0) throw std::invalid_argument("--param must be NAME=VALUE (got \"" + v + "\")");
      r.reference_model.params.push_back({v.substr(0, eq), parse_number("--param " + v.substr(0, eq), v.substr(eq + 1))});
    } else if (a == "--filter") {
      r.filter = parse_enum<wire::FilterKind>(a, v, "FILTER_");
      have_filter = true;
    } else if (a == "--ar-order") {
      const double n = parse_number(a, v);
      if (n < 1 || n > vrft::kMaxSpectralArOrder || n != std::floor(n))
        throw std::invalid_argument("--ar-order must be an integer 1.." + std::to_string(vrft::kMaxSpectralArOrder) +
                                    " (got " + v + ")");
      r.spectral_ar_order = static_cast<std::int32_t>(n);
    } else if (a == "--user-num") {
      r.user_filter.num = parse_list(a, v);
    } else if (a == "--user-den") {
      r.user_filter.den = parse_list(a, v);
    } else if (a.rfind("--trial-", 0) == 0 && design_flag(a, a.substr(8), v, r.trial)) {
      // a field of the guarded trial
    } else if (design_flag(a, a.substr(2), v, r.experiment)) {
      // a field of the experiment
    } else if (a == "--tones-hz") {
      r.experiment.tones_hz = parse_list(a, v);
    } else if (a == "--seed") {
      const double s = parse_number(a, v);
      if (s < 0 || s > 4294967295.0 || s != std::floor(s)) {
        throw std::invalid_argument("--seed must be an integer 0..4294967295 (got " + v + ")");
      }
      r.experiment.seed = static_cast<std::uint32_t>(s);
    } else if (a == "--policy") {
      if (v == "log") r.policy = wire::ApplyPolicy::APPLY_LOG_ONLY;
      else if (v == "approve") r.policy = wire::ApplyPolicy::APPLY_ON_APPROVAL;
      else if (v == "guarded") r.policy = wire::ApplyPolicy::APPLY_GUARDED_TRIAL;
      else throw std::invalid_argument("--policy must be log, approve or guarded (got \"" + v + "\")");
    } else if (a == "--experiment-timeout-s") {
      r.experiment_timeout_s = parse_positive(a, v);
    } else if (a == "--job-timeout-s") {
      r.job_timeout_s = parse_positive(a, v);
    } else if (a == "--job-id") {
      r.job_id = v;
    } else if (a == "--requester") {
      r.req.requester = v;
    } else if (a == "--wait-s") {
      t.wait_s = parse_positive(a, v);
      have_wait = true;
    } else {
      throw std::invalid_argument("unknown flag " + a);
    }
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
  if (r.req.requester.empty()) r.req.requester = default_requester;
  if (!have_wait) t.wait_s = r.job_timeout_s + 30.0;
  return t;
}

JobArgs parse_job_args(std::vector<std::string> args, bool needs_job, const std::string& default_requester) {
  JobArgs j;
  j.requester = default_requester;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--help" || a == "-h") {
      j.help = true;
      return j;
    }
    if (a == "--json") {
      j.json = true;
    } else if (a == "--requester" || a == "--wait-s") {
      if (i + 1 >= args.size()) throw std::invalid_argument(a + " needs a value");
      const std::string& v = args[++i];
      if (a == "--requester") j.requester = v;
      else j.wait_s = parse_positive(a, v);
    } else if (a.rfind("--", 0) == 0) {
      throw std::invalid_argument("unknown flag " + a);
    } else if (needs_job && j.job_id.empty()) {
      j.job_id = a;
    } else {
      throw std::invalid_argument("unexpected argument \"" + a + "\"");
    }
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

}  // namespace sintonia::tuner::cli
