#pragma once
// `sintonia campaign`: one recipe over a set of assets, a canary first and then waves, with a
// failure budget. This is the pure part: the plan, the decisions after each wave, which committed
// gains to roll back, the journal's lines and what a resumed campaign skips, and the report. The
// DDS shell (services/tuner/cli/src/campaign_main.cc) sends the TuningRequests, collects the
// JobResults, sends the rollbacks and writes the files; the tuner's job engine runs every job as
// it runs one from `sintonia tune`.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "sintonia/json/json.h"
#include "sintonia/wire/types.h"

namespace sintonia::tuner::campaign {

/// What the operator asked for (the flags of `sintonia campaign`).
struct Settings {
  std::string id;                   // the campaign's id: its jobs are <id>-<asset>-<attempt>
  std::vector<std::string> assets;  // in order, distinct, at least one
  std::string canary;               // one of assets; empty: the first
  int wave_size = 5;                // >= 1
  int failure_budget = 0;           // >= 0: the campaign stops once failures > failure_budget
  bool rollback_failing_wave = false;
  std::vector<std::string> loops;   // the recipe's loops (TuningRequest.loop_ids): what a rollback restores
};

/// An asset's state in a campaign. kDone, kFailed and kRolledBack are journalled.
enum class Outcome {
  kNotStarted,  // its wave never started
  kDone,        // its job ended PHASE_DONE
  kFailed,      // its job ended otherwise, was rejected, or gave no result in time
  kRolledBack,  // DONE, then its committed gains were rolled back with its failing wave
};
std::string to_string(Outcome o);  // NOT_STARTED, DONE, FAILED, ROLLED_BACK

struct AssetRecord {
  std::string asset;
  int wave = -1;              // the wave that ran it (0: the canary); -1: none
  Outcome outcome = Outcome::kNotStarted;
  bool from_journal = false;  // DONE in an earlier run of the same journal: skipped by this one
  int attempt = 0;            // how many jobs of this asset the journal and this run have started
  wire::JobResult result;     // the job's result (for a rejected or timed-out job: job_id, phase, reason)
  std::string rollback;       // what the rollback of its wave did ("" : none)
};

/// A wave: assets whose jobs run at once. Wave 0 is the canary, alone, unless the journal has it DONE.
struct Wave {
  int index = 0;
  bool canary = false;
  std::vector<std::string> assets;
};

/// One rollback request: GAIN_ROLLBACK of asset/loop from expected_version (the version the job
/// committed) to target_version (the version live before the campaign).
struct RollbackStep {
  std::string asset, loop;
  std::uint64_t expected_version = 0, target_version = 0;
};

/// What to do after a wave.
struct Verdict {
  bool stop = false;                   // failures > budget, or a job gave no result in time
  // With stop on the budget and rollback_failing_wave: the wave's DONE assets (not after a
  // timeout: a job without its result may still commit).
  std::vector<std::string> roll_back;
  std::string why;                     // why it stops ("" : it goes on)
};

/// A journal file's contents (journal_line() lines).
struct Journal {
  std::vector<AssetRecord> records;  // in file order
  std::size_t valid_bytes = 0;       // the bytes up to the last complete line (a torn tail is cut there)
};

/// One record as the journal line it is written as: a JSON object on one line, ending in '\n':
/// {"asset","wave","outcome","attempt","rollback","result": the JobResult as cli::result_json}.
std::string journal_line(const AssetRecord& r);
/// Parses a journal. A last line without its '\n' is a torn write: ignored, and valid_bytes stops
/// before it. Throws std::invalid_argument "LINE N: ..." for any other line that is not a
/// journal_line() (not JSON, no asset, an unknown outcome, a result of another asset).
Journal parse_journal(const std::string& text);

/// A campaign run: the plan from the settings and the journal, then the outcomes as they come.
class Campaign {
 public:
  /// Throws std::invalid_argument naming the flag: --assets empty or with a repeated asset,
  /// --canary not among the assets, --wave-size < 1, --failure-budget < 0. An asset whose last
  /// journal record is DONE is skipped (kept in the report as from_journal); the others run again.
  Campaign(Settings settings, const Journal& journal);

  const Settings& settings() const { return settings_; }
  /// The canary alone (unless it is DONE in the journal), then the remaining assets not DONE in
  /// the journal, in order, wave_size at a time.
  const std::vector<Wave>& waves() const { return waves_; }
  /// Starts `asset`'s job (its attempt counts up); returns its job id, <id>-<asset>-<attempt>.
  std::string start(const std::string& asset, int wave);
  /// The job of an asset of this run ended (or was rejected: a result with PHASE_FAILED and the
  /// reason). Returns the journal line to append. Throws std::logic_error for a job not started.
  std::string finish(const wire::JobResult& r);
  /// An asset's job gave no reply or no result in time (`reason` says which): a failure, not
  /// journalled (it may still end), and the campaign stops.
  void timed_out(const std::string& asset, const std::string& reason);
  /// After every job of `wave` finished or timed out: the failure accounting.
  Verdict end_wave(const Wave& wave);
  /// The rollbacks that restore the pre-campaign gains of a DONE asset: every loop of the recipe
  /// whose job committed (its result's figure "<loop>.committed" = 1), from the figure
  /// "<loop>.active_version" to pre_campaign["<asset>/<loop>"].version. A loop without a
  /// pre-campaign GainSet is named in `problems` instead.
  std::vector<RollbackStep> rollback_steps(const std::string& asset,
                                           const std::map<std::string, wire::GainSet>& pre_campaign,
                                           std::vector<std::string>& problems) const;
  /// The rollback of a DONE asset ended (one with steps or problems: a job that committed nothing
  /// stays DONE): ok (every step accepted) makes it kRolledBack; `note` says what was done.
  /// Returns the journal line to append.
  std::string rolled_back(const std::string& asset, bool ok, const std::string& note);

  /// Every asset, in campaign order.
  const std::vector<AssetRecord>& records() const { return records_; }
  int failures() const { return failures_; }
  bool had_timeout() const { return timed_out_; }  // a job gave no reply or result in time
  const std::string& stopped() const { return stopped_; }  // the last Verdict::why, "" if none

 private:
  AssetRecord& record(const std::string& asset);
  Settings settings_;
  std::vector<Wave> waves_;
  std::vector<AssetRecord> records_;
  std::map<std::string, std::string> asset_of_job_;
  int failures_ = 0;
  bool timed_out_ = false;
  std::string stopped_;
};

/// Exit code of a finished run: 0 every asset DONE (in this run or the journal); 3 a job gave no
/// result in time; 1 otherwise (a failure stopped the campaign, or failures within the budget).
int exit_code(const Campaign& c);

/// report.json: {"campaign","canary","wave_size","failure_budget","rollback_failing_wave",
/// "failures","stopped","exit_code","assets":[{"asset","wave","outcome","from_journal","job_id",
/// "final_phase","reason","old_gains","new_gains","jmr_before","jmr_after","report_path",
/// "rollback"}]} (gains as cli::result_json's; NaN as null).
json::Json report_json(const Campaign& c);
/// report.md: the settings, why it stopped, and one table row per asset with the same fields.
std::string report_markdown(const Campaign& c);

}  // namespace sintonia::tuner::campaign
