#include "sintonia/tuner/report_writer.h"

#include <plplot.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "sintonia/json/json.h"
#include "sintonia/text/text.h"
#include "sintonia/gain_text/gain_text.h"

namespace sintonia::tuner {
namespace {

template <class E>
std::string ename(E e) {
  const auto i = static_cast<std::size_t>(e);
  const auto& n = wire::EnumInfo<E>::kNames;
  return i < n.size() ? std::string(n[i]) : std::to_string(i);
}

json::Json gains_json(const wire::GainSet& g) {
  return {{"version", g.version}, {"hash", text::hex(g.hash)}, {"names", g.names}, {"values", g.values}};
}

// "kp = 0.8, ki = 0.1 (v2, hash 1f3a...)" for a table cell; "-" for an empty set.
std::string gains_cell(const wire::GainSet& g) {
  std::ostringstream o;
  for (std::size_t i = 0; i < g.values.size(); ++i) o << (i ? ", " : "") << gain_text::gain_name(g, i) << " = " << g.values[i];
  if (g.version) o << " (v" << g.version << ", hash " << std::hex << g.hash << std::dec << ")";
  return g.values.empty() ? "-" : o.str();
}

// Free text in a table cell: a '|' would end the cell.
std::string md_cell(const std::string& t) {
  std::string o;
  for (const char c : t) {
    if (c == '|') o += "\\|";
    else if (c == '\n') o += ' ';
    else o += c;
  }
  return o;
}

std::string md_num(double v) {
  if (!std::isfinite(v)) return "-";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

}  // namespace

std::string report_json(const JobReport& r, const std::vector<std::string>& plot_files) {
  json::Json steps = json::Json::array();
  for (const StepReport& s : r.steps) {
    const DataQuality& q = s.quality;
    json::Json figures = json::Json::object();
    for (const auto& f : s.figures) figures[f.name] = f.value;
    steps.push_back({{"name", s.name}, {"loop_id", s.loop_id}, {"method", s.method}, {"outcome", s.outcome},
                     {"old_gains", gains_json(s.old_gains)}, {"new_gains", gains_json(s.new_gains)},
                     {"jmr_before", s.jmr_before}, {"jmr_after", s.jmr_after}, {"jmr_predicted", s.jmr_predicted},
                     {"jmr_predicted_current", s.jmr_predicted_current}, {"jvr", s.jvr},
                     {"condition_number", s.condition_number}, {"k_flexible", s.k_flexible},
                     {"verified", s.verified}, {"verification", s.verification},
                     {"max_pole_modulus", s.max_pole_modulus}, {"arx_order", s.arx_order},
                     {"data_quality",
                      {{"ok", q.ok}, {"reason", q.reason}, {"samples", q.samples}, {"gap_count", q.gap_count},
                       {"expected_samples", q.expected_samples}, {"received_samples", q.received_samples},
                       {"pe_order", q.pe_order}, {"regressor_condition_number", q.regressor_condition_number},
                       {"regressor_rank", q.regressor_rank}, {"u_rms", q.u_rms}, {"y_rms", q.y_rms}}},
                     {"figures", std::move(figures)}});
  }
  json::Json trials = json::Json::array();
  for (std::size_t i = 0; i < r.trials.size(); ++i) {
    const TrialTrace& t = r.trials[i];
    trials.push_back({{"name", t.name}, {"loop_id", t.loop_id}, {"ts_s", t.ts_s}, {"samples", t.output.size()},
                      {"data", "trial_" + std::to_string(i + 1) + ".csv"}});
  }
  return json::dump({{"job_id", r.job_id}, {"asset_id", r.asset_id}, {"recipe", r.recipe}, {"requester", r.requester},
                     {"policy", ename(r.policy)}, {"final_phase", ename(r.final_phase)}, {"reason", r.reason},
                     {"steps", std::move(steps)}, {"trials", std::move(trials)}, {"plots", plot_files}},
                    2) +
         "\n";
}

std::string report_markdown(const JobReport& r, const std::vector<std::string>& plot_files) {
  std::ostringstream o;
  o << "# Tuning job " << r.job_id << "\n\n"
    << "- Asset: " << r.asset_id << ", recipe: " << r.recipe << ", requested by: " << r.requester << "\n"
    << "- Apply policy: " << ename(r.policy) << "\n"
    << "- Final phase: **" << ename(r.final_phase) << "**" << (r.reason.empty() ? "" : " — " + r.reason) << "\n\n"
    << "J_MR = mean[(y − Td r)²]. *Measured* figures come from trials on the loop (before: the step's own trial "
       "with the old gains; after: the guarded or validation trial with the new gains). *Predicted* figures "
       "come from an ARX model identified from the same data, closed with the candidate (and with the gains in "
       "service), independent of the VRFT fit.\n\n";
  for (const auto& s : r.steps) {
    o << "## " << s.name << " (" << s.loop_id << ")\n\n"
      << "Outcome: " << s.outcome << "\n\n"
      << "| | value |\n|---|---|\n"
      << "| method | " << s.method << " |\n"
      << "| old gains | " << gains_cell(s.old_gains) << " |\n"
      << "| new gains | " << gains_cell(s.new_gains) << " |\n"
      << "| J_MR before (measured) | " << md_num(s.jmr_before) << " |\n"
      << "| J_MR before (predicted, gains in service) | " << md_num(s.jmr_predicted_current) << " |\n"
      << "| J_MR after (measured) | " << md_num(s.jmr_after) << " |\n"
      << "| J_MR after (predicted, candidate) | " << md_num(s.jmr_predicted) << " |\n"
      << "| J_VR | " << md_num(s.jvr) << " |\n"
      << "| VRFT regressor condition number | " << md_num(s.condition_number) << " |\n";
    if (std::isfinite(s.k_flexible)) o << "| flexible VRFT k | " << md_num(s.k_flexible) << " |\n";
    o << "| data quality | " << (s.quality.ok ? "ok" : "REJECTED: " + md_cell(s.quality.reason)) << " |\n"
      << "| samples (received/expected, gaps) | " << s.quality.samples << " (" << s.quality.received_samples << "/"
      << s.quality.expected_samples << ", " << s.quality.gap_count << ") |\n"
      << "| PE order of u | " << s.quality.pe_order << " |\n"
      << "| gate regressor condition number | " << md_num(s.quality.regressor_condition_number) << " |\n"
      << "| verification | "
      << (s.verification.empty() ? std::string("-")  // a step that verifies nothing (a validation trial)
                                 : (s.verified ? "passed: " : "not passed: ") + md_cell(s.verification))
      << " |\n"
      << "| ARX order used | " << s.arx_order << " |\n";
    for (const auto& f : s.figures) o << "| " << f.name << " | " << md_num(f.value) << " |\n";
    o << "\n";
  }
  if (!plot_files.empty()) {
    o << "## Trials\n\n";
    for (std::size_t i = 0; i < plot_files.size(); ++i)
      o << "![" << (i < r.trials.size() ? r.trials[i].name : plot_files[i]) << "](" << plot_files[i] << ")\n\n";
  }
  return o.str();
}

void plot_trial(const TrialTrace& t, const std::string& png_path, int width, int height) {
  const std::size_t n = t.output.size();
  if (n == 0 || t.reference.size() != n || t.model_output.size() != n || t.control.size() != n)
    throw std::invalid_argument("trace: reference, output, model_output and control must be non-empty and of equal "
                                "length (got " + std::to_string(t.reference.size()) + ", " + std::to_string(n) + ", " +
                                std::to_string(t.model_output.size()) + ", " + std::to_string(t.control.size()) + ")");
  {
    std::ofstream probe(png_path, std::ios::binary);
    if (!probe) throw std::runtime_error("cannot write plot '" + png_path + "'");
  }
  const double ts = t.ts_s > 0.0 ? t.ts_s : 1.0;
  std::vector<PLFLT> x(n), r(t.reference.begin(), t.reference.end()), y(t.output.begin(), t.output.end()),
      ym(t.model_output.begin(), t.model_output.end()), u(t.control.begin(), t.control.end());
  for (std::size_t k = 0; k < n; ++k) x[k] = static_cast<PLFLT>(k) * ts;
  auto range = [](const std::vector<std::vector<PLFLT>*>& vs) {
    double lo = INFINITY, hi = -INFINITY;
    for (const auto* v : vs)
      for (double a : *v)
        if (std::isfinite(a)) {
          lo = std::min(lo, a);
          hi = std::max(hi, a);
        }
    if (!std::isfinite(lo)) lo = -1, hi = 1;
    const double pad = hi > lo ? 0.05 * (hi - lo) : 1.0;
    return std::pair<double, double>{lo - pad, hi + pad};
  };
  // PLplot keeps global state per stream: a fresh stream per plot, ended before returning.
  PLINT old_stream = 0;
  plgstrm(&old_stream);
  PLINT stream = 0;
  plmkstrm(&stream);
  plsdev("pngcairo");
  plsfnam(png_path.c_str());
  char geometry[64];
  std::snprintf(geometry, sizeof geometry, "%dx%d", width, height);
  plsetopt("geometry", geometry);
  plscolbg(255, 255, 255);
  plssub(1, 1);
  plinit();
  pladv(0);  // start the page: viewports set before it are not drawn
  plscol0(1, 0, 0, 0);        // axes, black
  plscol0(2, 120, 120, 120);  // reference, grey
  plscol0(3, 0, 90, 200);     // output, blue
  plscol0(4, 220, 60, 0);     // reference-model output, orange
  plscol0(5, 0, 140, 60);     // control, green
  const auto [ylo, yhi] = range({&r, &y, &ym});
  plvpor(0.11, 0.97, 0.45, 0.92);
  plwind(x.front(), x.back(), ylo, yhi);
  plcol0(1);
  plbox("bcnstg", 0.0, 0, "bcnstvg", 0.0, 0);
  pllab("", "signal", t.name.c_str());
  const auto line = [&](int col, PLFLT w, std::vector<PLFLT>& v) {
    plcol0(col);
    plwidth(w);
    plline(static_cast<PLINT>(n), x.data(), v.data());
  };
  line(2, 1.5, r);
  line(4, 2.0, ym);
  line(3, 1.5, y);
  plwidth(1.0);
  // Legend.
  PLINT opt[3] = {PL_LEGEND_LINE, PL_LEGEND_LINE, PL_LEGEND_LINE};
  PLINT text_colors[3] = {1, 1, 1}, line_colors[3] = {2, 3, 4}, line_styles[3] = {1, 1, 1};
  PLFLT line_widths[3] = {1.5, 1.5, 2.0};
  const char* texts[3] = {"reference r", "output y", "reference model Td r"};
  PLFLT lw = 0, lh = 0;
  pllegend(&lw, &lh, PL_LEGEND_BACKGROUND | PL_LEGEND_BOUNDING_BOX, PL_POSITION_RIGHT | PL_POSITION_TOP | PL_POSITION_INSIDE,
           0.0, 0.0, 0.06, 0, 1, 1, 0, 0, 3, opt, 1.0, 1.0, 2.0, 0.0, text_colors, texts, nullptr, nullptr, nullptr,
           nullptr, line_colors, line_styles, line_widths, nullptr, nullptr, nullptr, nullptr);
  const auto [ulo, uhi] = range({&u});
  plvpor(0.11, 0.97, 0.11, 0.35);
  plwind(x.front(), x.back(), ulo, uhi);
  plcol0(1);
  plbox("bcnstg", 0.0, 0, "bcnstvg", 0.0, 0);
  pllab("time [s]", "control u", "");
  line(5, 1.5, u);
  plend1();
  plsstrm(old_stream);
  std::error_code ec;
  if (std::filesystem::file_size(png_path, ec) == 0 || ec)
    throw std::runtime_error("PLplot wrote no image to '" + png_path + "'");
}

namespace {

// Through a temporary file and a rename, so that a reader never sees half a file.
void write_atomically(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << text;
    out.close();
    if (!out) throw std::runtime_error("cannot write '" + tmp + "'");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw std::runtime_error("cannot rename '" + tmp + "' to '" + path + "': " + ec.message());
}

}  // namespace

std::string trial_csv(const TrialTrace& t) {
  std::ostringstream o;
  o << "k,t_s,reference,output,model_output,control\n";
  const auto at = [](const std::vector<double>& v, std::size_t k) { return k < v.size() ? text::num(v[k]) : std::string(); };
  const std::size_t n =
      std::max({t.reference.size(), t.output.size(), t.model_output.size(), t.control.size()});
  for (std::size_t k = 0; k < n; ++k) {
    o << k << "," << text::num(static_cast<double>(k) * t.ts_s) << "," << at(t.reference, k) << "," << at(t.output, k)
      << "," << at(t.model_output, k) << "," << at(t.control, k) << "\n";
  }
  return o.str();
}

ReportFiles write_report(const JobReport& r, const std::string& root_dir) {
  namespace fs = std::filesystem;
  ReportFiles f;
  f.dir = (fs::path(root_dir) / r.job_id).string();
  std::error_code ec;
  fs::create_directories(f.dir, ec);
  if (ec) throw std::runtime_error("cannot create report folder '" + f.dir + "': " + ec.message());
  // Data first, plots next, the summaries last: a plot that fails costs neither the data nor the report.
  std::vector<std::string> names;
  std::string plot_error;
  for (std::size_t i = 0; i < r.trials.size(); ++i) {
    const std::string stem = (fs::path(f.dir) / ("trial_" + std::to_string(i + 1))).string();
    write_atomically(stem + ".csv", trial_csv(r.trials[i]));
    f.data.push_back(stem + ".csv");
    try {
      plot_trial(r.trials[i], stem + ".png");
      names.push_back(fs::path(stem + ".png").filename().string());
      f.plots.push_back(stem + ".png");
    } catch (const std::exception& e) {
      if (plot_error.empty()) plot_error = e.what();
    }
  }
  f.json = (fs::path(f.dir) / "report.json").string();
  f.markdown = (fs::path(f.dir) / "report.md").string();
  write_atomically(f.json, report_json(r, names));
  write_atomically(f.markdown, report_markdown(r, names));
  if (!plot_error.empty()) throw std::runtime_error("report '" + f.dir + "' written without a plot: " + plot_error);
  return f;
}

}  // namespace sintonia::tuner
