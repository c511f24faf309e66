#pragma once
// The flags of `sintonia campaign` (pure: the fleet file is read, nothing is sent).
#include <optional>
#include <string>
#include <vector>

#include "sintonia/campaign/campaign.h"
#include "sintonia/fleet/fleet_file.h"
#include "sintonia/tuner/tune_args.h"

namespace sintonia::tuner::campaign {

/// Flags:
///   --assets A,B,C | --kind KIND --fleet FILE   the assets (--kind: every [plant ID] of that kind in
///                   FILE, in file order; with --assets, --fleet checks that each asset and loop is in it)
///   --canary ASSET (the first)  --wave-size N (5)  --failure-budget K (0)  --rollback-failing-wave
///   --journal FILE  --report DIR  --id ID (campaign-<ms>-<pid>)  --json
/// and every flag of `sintonia tune` but --asset and --job-id (the recipe, parse_tune_args; its
/// --wait-s is each wave's wait for its results, its --discovery-s the wait for the tuner).
struct CampaignArgs {
  Settings settings;
  cli::TuneArgs tune;  // the recipe; request.asset_id and request.job_id are set per asset
  std::string journal_path, report_dir;
  bool json = false;
  std::optional<std::string> help;  // --help, --version or --complete-words: the text to print (exit 0)
};

/// Throws std::invalid_argument naming the flag (a ConfigError naming the file and line for a bad
/// fleet file). `default_id` fills --id when absent.
CampaignArgs parse_campaign_args(const std::vector<std::string>& args, const std::string& default_id,
                                 const cli::MoreFlags& more = {});

/// The ids of the [plant ID] sections whose `kind` is `kind`, in file order.
std::vector<std::string> assets_of_kind(const fleet::FleetFile& fleet, const std::string& kind);

}  // namespace sintonia::tuner::campaign
