#pragma once
// The job report on disk (issue 6 §5): a folder per job holding report.json (machine-readable),
// report.md (for an engineer), one CSV and one PNG per trial (reference, output, reference-model output
// and control signal), drawn with PLplot's pngcairo device. Not pure: the shell calls it for the
// engine's WriteReport action.
#include <string>
#include <vector>

#include "sintonia/tuner/job_types.h"

namespace sintonia::tuner {

/// report.json: {"job_id", "asset_id", "recipe", "requester", "policy", "final_phase", "reason",
///  "steps": [{"name", "loop_id", "method", "outcome", "old_gains": {"version", "names", "values"},
///  "new_gains": {...}, "jmr_before", "jmr_after", "jmr_predicted", "jmr_predicted_current", "jvr",
///  "condition_number", "k_flexible", "verified", "verification", "max_pole_modulus", "arx_order",
///  "data_quality": {"ok", "reason", "samples", "gap_count", "expected_samples", "received_samples",
///  "pe_order", "regressor_condition_number", "regressor_rank", "u_rms", "y_rms"}, "figures": {...}}],
///  "trials": [{"name", "loop_id", "ts_s", "samples", "data"}], "plots": [file names]}. Numbers read back exactly (sintonia/json); NaN/Inf as null.
std::string report_json(const JobReport& r, const std::vector<std::string>& plot_files = {});
/// report.md: a summary table per step (old/new gains, J_MR measured and predicted, data quality,
/// verification) and the plots.
std::string report_markdown(const JobReport& r, const std::vector<std::string>& plot_files = {});

/// Draws one trial into png_path (pngcairo, width x height pixels): top panel reference, output
/// and reference-model output against time; bottom panel the control signal. Throws
/// std::runtime_error naming the path when the file cannot be written, std::invalid_argument
/// naming "trace" when the signals are empty or of different lengths.
void plot_trial(const TrialTrace& trace, const std::string& png_path, int width = 1000, int height = 700);

/// One trial's samples as CSV: k,t_s,reference,output,model_output,control (numbers read back
/// exactly; a missing value is an empty field).
std::string trial_csv(const TrialTrace& trace);

struct ReportFiles {
  std::string dir, json, markdown;
  std::vector<std::string> data, plots;  // full paths: trial_<i>.csv, trial_<i>.png
};

/// Writes root_dir/<job_id>/{trial_<i>.csv, trial_<i>.png, report.json, report.md} (i from 1,
/// creating the folders), each text file through a temporary file and a rename. Throws
/// std::runtime_error naming the path on an I/O error; when a plot cannot be drawn, after
/// writing everything else.
ReportFiles write_report(const JobReport& r, const std::string& root_dir);

}  // namespace sintonia::tuner
