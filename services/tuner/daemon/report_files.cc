#include "report_files.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace sintonia::tuner {
namespace {

std::string num(double v) {
  if (!std::isfinite(v)) return "null";  // JSON has no NaN
  char text[32];
  std::snprintf(text, sizeof text, "%.17g", v);
  return text;
}

std::string str(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char esc[8];
          std::snprintf(esc, sizeof esc, "\\u%04x", static_cast<unsigned>(c));
          out += esc;
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

std::string gains(const wire::GainSet& g) {
  std::ostringstream o;
  o << "{\"loop_id\": " << str(g.loop_id) << ", \"version\": " << g.version << ", \"hash\": " << g.hash
    << ", \"values\": {";
  for (std::size_t i = 0; i < g.values.size(); ++i) {
    o << (i ? ", " : "") << str(i < g.names.size() ? g.names[i] : "g" + std::to_string(i)) << ": "
      << num(g.values[i]);
  }
  o << "}}";
  return o.str();
}

std::string gains_text(const wire::GainSet& g) {
  std::ostringstream o;
  o << "v" << g.version << " [";
  for (std::size_t i = 0; i < g.values.size(); ++i) {
    o << (i ? " " : "") << (i < g.names.size() ? g.names[i] : "g" + std::to_string(i)) << "=" << num(g.values[i]);
  }
  o << "]";
  return o.str();
}

const char* policy_name(wire::ApplyPolicy p) {
  switch (p) {
    case wire::ApplyPolicy::APPLY_LOG_ONLY: return "log";
    case wire::ApplyPolicy::APPLY_ON_APPROVAL: return "approve";
    case wire::ApplyPolicy::APPLY_GUARDED_TRIAL: return "guarded";
  }
  return "?";
}

void write_atomically(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    f << text;
    f.flush();
    if (!f) throw std::runtime_error("report: cannot write " + tmp);
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw std::runtime_error("report: rename " + tmp + ": " + ec.message());
}

}  // namespace

std::string report_json(const JobReport& r) {
  std::ostringstream o;
  o << "{\n  \"job_id\": " << str(r.job_id) << ",\n  \"asset_id\": " << str(r.asset_id)
    << ",\n  \"recipe\": " << str(r.recipe) << ",\n  \"requester\": " << str(r.requester)
    << ",\n  \"policy\": " << str(policy_name(r.policy)) << ",\n  \"final_phase\": " << str(phase_name(r.final_phase))
    << ",\n  \"reason\": " << str(r.reason) << ",\n  \"steps\": [";
  for (std::size_t i = 0; i < r.steps.size(); ++i) {
    const StepReport& s = r.steps[i];
    const DataQuality& q = s.quality;
    o << (i ? "," : "") << "\n    {\"name\": " << str(s.name) << ", \"loop_id\": " << str(s.loop_id)
      << ", \"method\": " << str(s.method) << ", \"outcome\": " << str(s.outcome)
      << ",\n     \"old_gains\": " << gains(s.old_gains) << ",\n     \"new_gains\": " << gains(s.new_gains)
      << ",\n     \"jmr_before\": " << num(s.jmr_before) << ", \"jmr_after\": " << num(s.jmr_after)
      << ", \"jmr_predicted\": " << num(s.jmr_predicted)
      << ", \"jmr_predicted_current\": " << num(s.jmr_predicted_current) << ", \"jvr\": " << num(s.jvr)
      << ", \"condition_number\": " << num(s.condition_number) << ", \"k_flexible\": " << num(s.k_flexible)
      << ",\n     \"verified\": " << (s.verified ? "true" : "false") << ", \"verification\": " << str(s.verification)
      << ", \"max_pole_modulus\": " << num(s.max_pole_modulus) << ", \"arx_order\": " << s.arx_order
      << ",\n     \"quality\": {\"ok\": " << (q.ok ? "true" : "false") << ", \"reason\": " << str(q.reason)
      << ", \"samples\": " << q.samples << ", \"gap_count\": " << q.gap_count
      << ", \"expected_samples\": " << q.expected_samples << ", \"received_samples\": " << q.received_samples
      << ", \"pe_order\": " << q.pe_order << ", \"regressor_condition_number\": " << num(q.regressor_condition_number)
      << ", \"regressor_rank\": " << q.regressor_rank << ", \"u_rms\": " << num(q.u_rms)
      << ", \"y_rms\": " << num(q.y_rms) << "},\n     \"figures\": {";
    for (std::size_t f = 0; f < s.figures.size(); ++f) {
      o << (f ? ", " : "") << str(s.figures[f].name) << ": " << num(s.figures[f].value);
    }
    o << "}}";
  }
  o << "\n  ],\n  \"trials\": [";
  for (std::size_t i = 0; i < r.trials.size(); ++i) {
    const TrialTrace& t = r.trials[i];
    o << (i ? "," : "") << "\n    {\"name\": " << str(t.name) << ", \"loop_id\": " << str(t.loop_id)
      << ", \"ts_s\": " << num(t.ts_s) << ", \"samples\": " << t.reference.size() << ", \"file\": "
      << str("trial_" + std::to_string(i) + ".csv") << "}";
  }
  o << "\n  ]\n}\n";
  return o.str();
}

std::string report_summary(const JobReport& r) {
  std::ostringstream o;
  o << "job " << r.job_id << " asset " << r.asset_id << " recipe " << r.recipe << " policy " << policy_name(r.policy)
    << " by " << r.requester << ": " << phase_name(r.final_phase);
  if (!r.reason.empty()) o << " (" << r.reason << ")";
  o << "\n";
  for (const StepReport& s : r.steps) {
    o << "  " << s.name << " loop " << s.loop_id << " " << s.method << ": " << s.outcome << "; "
      << gains_text(s.old_gains) << " -> " << gains_text(s.new_gains) << "; J_MR before " << num(s.jmr_before)
      << " after " << num(s.jmr_after) << " predicted " << num(s.jmr_predicted) << "; verified "
      << (s.verified ? "yes" : "no");
    if (!s.verification.empty()) o << " (" << s.verification << ")";
    o << "\n";
  }
  return o.str();
}

std::vector<std::string> write_report_files(const std::string& dir, const JobReport& r) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::runtime_error("report: cannot create " + dir + ": " + ec.message());
  std::vector<std::string> paths{dir + "/report.json", dir + "/summary.txt"};
  write_atomically(paths[0], report_json(r));
  write_atomically(paths[1], report_summary(r));
  for (std::size_t i = 0; i < r.trials.size(); ++i) {
    const TrialTrace& t = r.trials[i];
    std::ostringstream o;
    o << "k,t_s,reference,output,model_output,control\n";
    const auto at = [](const std::vector<double>& v, std::size_t k) {
      return k < v.size() ? num(v[k]) : std::string();
    };
    for (std::size_t k = 0; k < t.reference.size(); ++k) {
      o << k << "," << num(static_cast<double>(k) * t.ts_s) << "," << at(t.reference, k) << "," << at(t.output, k)
        << "," << at(t.model_output, k) << "," << at(t.control, k) << "\n";
    }
    paths.push_back(dir + "/trial_" + std::to_string(i) + ".csv");
    write_atomically(paths.back(), o.str());
  }
  return paths;
}

}  // namespace sintonia::tuner
