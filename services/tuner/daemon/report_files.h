#pragma once
// The job report on disk, written by the daemon for WriteReport actions (a stop-gap until the
// engine's report library lands in services/tuner/report):
//   <dir>/report.json        every figure of every step (NaN written as null), the gain sets
//   <dir>/summary.txt        one line per step: name, loop, outcome, old -> new gains, J_MR
//   <dir>/trial_<i>.csv      each trial trace: k, t_s, reference, output, model_output, control
#include <string>
#include <vector>

#include "sintonia/tuner/job_types.h"

namespace sintonia::tuner {

/// The report as JSON text (pure).
std::string report_json(const JobReport& r);
/// The summary text (pure).
std::string report_summary(const JobReport& r);

/// Creates `dir` and writes the files above (each through a temporary file and a rename). Returns
/// the paths written; throws std::runtime_error naming the path on an I/O error.
std::vector<std::string> write_report_files(const std::string& dir, const JobReport& r);

}  // namespace sintonia::tuner
