#pragma once
// `sintonia tune` and the job commands (watch, jobs, abort, approve, reject): the pure part —
// flags to a TuningRequest, and the text/JSON renderings of JobStatus and JobResult. The DDS part
// is tune_main.cc.
#include <optional>
#include <string>
#include <vector>

#include "sintonia/cli_args/cli_args.h"
#include "sintonia/json/json.h"
#include "sintonia/wire/types.h"

namespace sintonia::tuner::cli {

/// Flags of `sintonia tune` (each names one TuningRequest field; lists are comma- or
/// space-separated; a flag given twice: the last wins, except --loop and --param, which add):
///   --asset ID --loop ID[,ID...] --recipe generic|quadcopter_cascade|ups|lpv
///   --method standard|iv|flexible|lpv|feedback|joint
///   --class p|pi|pid|linear_tf|resonant|lpv_pid|feedback_gain
///   --reference explicit|quadcopter_rate|quadcopter_angle|quadcopter_velocity|ups|second_order
///   --num LIST --den LIST (explicit model)   --param NAME=VALUE (designer parameters)
///   --filter td_one_minus_td|unity|td_squared_normalized|user|spectral|td_squared (default: the method's,
///     sintonia/vrft/design.h default_prefilter)  --user-num LIST --user-den LIST  --ar-order N (spectral)
///   --excitation multisine|square|prbs|steps|pulse_train|pulse_train_x5|sine|ref_steps
///   --amplitude A --offset O --duration-s S --period-s S --tones-hz LIST --seed N
///   --levels LIST (steps, ref_steps: offset + amplitude * each level, held period-s, in order)
///   --output-limit Y --max-saturation-s S
///   --trial-excitation pulse_train|pulse_train_x5|sine|ref_steps --trial-amplitude A
///   --trial-offset O --trial-duration-s S --trial-period-s S --trial-levels LIST
///                (the guarded trial of the generic and lpv recipes; it keeps --output-limit and
///                --max-saturation-s; without --trial-amplitude the trial follows the experiment)
///   --policy log|approve|guarded   --experiment-timeout-s S (60)  --job-timeout-s S (600)
///   --job-id ID  --wait-s S (job_timeout_s + 30)  --json
///   --spec FILE: "flag = value" lines (flag without the dashes; '#' comments; only loop and param
///                may be given twice), read first, so the command line overrides them (--loop and
///                --param add).
struct TuneArgs {
  wire::TuningRequest request;
  double wait_s = 0.0;
  double discovery_s = 10.0;  // how long to wait for a tuner to be discovered
  bool json = false;
  std::optional<std::string> help;  // --help, --version or --complete-words: the text to print (exit 0)
};

using cli_args::MoreFlags;

/// Throws std::invalid_argument naming the flag and the allowed values, e.g.
/// "--policy must be log, approve or guarded (got \"maybe\")". `default_job_id` fills --job-id
/// when absent; required: --asset, --loop, --class (generic and lpv), --reference. The requester is
/// not a flag: the tuner takes the identity the request was sent under (--identity).
TuneArgs parse_tune_args(std::vector<std::string> args, const std::string& default_job_id,
                         const MoreFlags& more = {});

/// Flags of watch/abort/approve/reject (`command`): JOB [--wait-s S (30)] [--json];
/// jobs: no JOB, --wait-s S (2).
struct JobArgs {
  std::string job_id;
  double wait_s = 30.0;
  bool json = false;
  std::optional<std::string> help;  // as TuneArgs::help
};
JobArgs parse_job_args(std::vector<std::string> args, bool needs_job, const std::string& command = "watch",
                       const MoreFlags& more = {});

/// "[#####.....]  45%": width cells between the brackets, round(pct/100 * width) of them filled
/// (half away from zero); pct clamped to 0..100, NaN as 0.
std::string progress_bar(double pct, int width);
/// One status line: "job J asset/loop PHASE_X 45% message".
std::string status_line(const wire::JobStatus& s);
/// The final result, several lines: phase, reason, old -> new gains, figures, report path.
std::string result_text(const wire::JobResult& r);
/// The final result as one JSON object (NaN as null).
std::string result_json(const wire::JobResult& r);
/// result_json() read back (null as NaN; a gain set's names from its "values" keys). Throws
/// std::invalid_argument naming the first missing or mistyped key.
wire::JobResult result_from_json(const json::Json& j);
/// PHASE_DONE: 0; PHASE_FAILED, PHASE_ABORTED, PHASE_ROLLED_BACK: 1; other (not final): -1.
int exit_code_of(wire::JobPhase p);
bool is_final(wire::JobPhase p);
std::string phase_text(wire::JobPhase p);
std::string status_text(wire::ReplyStatus s);

}  // namespace sintonia::tuner::cli
