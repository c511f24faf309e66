#include "sintonia/campaign/campaign_args.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "sintonia/cli_args/cli_args.h"

namespace sintonia::tuner::campaign {
namespace {

std::vector<std::string> split_list(const std::string& v) {
  std::vector<std::string> out;
  std::string cur;
  for (const char c : v + ",") {
    if (c == ',') {
      if (!cur.empty()) out.push_back(cur);
      cur.clear();
    } else if (c != ' ') {
      cur += c;
    }
  }
  return out;
}

int parse_count(const std::string& flag, const std::string& v, int lo) {
  const double n = cli_args::number(flag, v);
  if (n < lo || n > 1e6 || n != std::floor(n))
    throw std::invalid_argument(flag + " must be an integer >= " + std::to_string(lo) + " (got " + v + ")");
  return static_cast<int>(n);
}

// Every asset and recipe loop is in the fleet file (a [loop ASSET LOOP] section).
void check_in_fleet(const fleet::FleetFile& f, const std::vector<std::string>& assets,
                    const std::vector<std::string>& loops) {
  for (const auto& a : assets) {
    for (const auto& l : loops) {
      bool found = false;
      for (const config::Section* s : f.of_type("loop")) found = found || s->ids() == std::vector<std::string>{a, l};
      if (!found) throw std::invalid_argument("--fleet " + f.path + ": asset '" + a + "' has no [loop " + a + " " + l + "]");
    }
  }
}

}  // namespace

std::vector<std::string> assets_of_kind(const fleet::FleetFile& fleet, const std::string& kind) {
  std::vector<std::string> out;
  for (const config::Section* s : fleet.of_type("plant")) {
    if (s->text_or("kind", "") != kind) continue;
    for (const auto& id : s->ids()) out.push_back(id);
  }
  return out;
}

CampaignArgs parse_campaign_args(const std::vector<std::string>& args, const std::string& default_id,
                                 const cli::MoreFlags& more) {
  CampaignArgs c;
  Settings& s = c.settings;
  s.id = default_id;
  std::string kind, fleet_path;
  CLI::App app("Tunes a set of assets with one recipe through the tuner daemon: a canary first, then waves of\n"
               "assets at once, stopping when more jobs fail than the failure budget allows.",
               "sintonia campaign");
  cli_args::describe(app, "sintonia-campaign",
                     "--assets A,B,C | --kind KIND --fleet FILE [campaign options] RECIPE FLAGS [transport flags]",
                     "RECIPE FLAGS: those of `sintonia tune` (sintonia tune --help) but --asset and --job-id;\n"
                     "its --wait-s is how long each wave waits for its results.\n"
                     "exit: 0 every asset done, 1 a failure (the campaign stopped, or within the budget),\n"
                     "2 usage, 3 no tuner or no result in time\n");
  app.allow_extras();
  app.add_option_function<std::string>("--assets", [&s](const std::string& v) { s.assets = split_list(v); },
                                       "the assets, in order")
      ->type_name("A,B,C");
  app.add_option("--kind", kind, "every asset of this plant kind in --fleet")->type_name("KIND");
  app.add_option("--fleet", fleet_path, "the fleet file (deploy/fleet/*.conf)")->type_name("FILE");
  app.add_option("--canary", s.canary, "tuned first, alone (the first asset)")->type_name("ASSET");
  app.add_option_function<std::string>(
         "--wave-size", [&s](const std::string& v) { s.wave_size = parse_count("--wave-size", v, 1); },
         "assets tuned at once after the canary (5)")
      ->type_name("N");
  app.add_option_function<std::string>(
         "--failure-budget", [&s](const std::string& v) { s.failure_budget = parse_count("--failure-budget", v, 0); },
         "failed jobs tolerated; one more stops the campaign (0)")
      ->type_name("K");
  app.add_flag("--rollback-failing-wave", s.rollback_failing_wave,
               "when the budget is spent, roll the wave's committed gains back to the pre-campaign versions");
  app.add_option("--journal", c.journal_path, "one line per finished job (fsync); the same journal resumes: DONE\nassets are skipped")
      ->type_name("FILE");
  app.add_option("--report", c.report_dir, "write report.json and report.md there")->type_name("DIR");
  app.add_option("--id", s.id, "the campaign's id; its jobs are ID-ASSET-ATTEMPT (campaign-<ms>-<pid>)")->type_name("ID");
  app.add_flag("--json", c.json, "print the report as JSON");
  if (more) more(app);
  std::vector<std::string> recipe;
  std::ostringstream printed;
  if (cli_args::parse_known(app, args, printed, recipe) == cli_args::Parsed::kPrinted) {
    c.help = printed.str();
    // The completion words: the recipe's flags too.
    for (const auto& a : args)
      if (a == "--complete-words") *c.help += *cli::parse_tune_args({"--complete-words"}, "").help;
    return c;
  }
  for (const auto& a : recipe) {
    if (a == "--asset") throw std::invalid_argument("--asset: a campaign names its assets with --assets or --kind");
    if (a == "--job-id") throw std::invalid_argument("--job-id: a campaign names its jobs ID-ASSET-ATTEMPT (--id)");
  }
  if (s.id.empty()) throw std::invalid_argument("--id must not be empty");
  if (!kind.empty() && !s.assets.empty()) throw std::invalid_argument("--assets and --kind: give one of them");
  if (kind.empty() && s.assets.empty()) throw std::invalid_argument("--assets A,B,C or --kind KIND is required");
  std::optional<fleet::FleetFile> fleet;
  if (!fleet_path.empty()) fleet = fleet::read_fleet_file(fleet_path);
  if (!kind.empty()) {
    if (!fleet) throw std::invalid_argument("--kind needs --fleet FILE");
    s.assets = assets_of_kind(*fleet, kind);
    if (s.assets.empty()) throw std::invalid_argument("--kind " + kind + ": no [plant] of that kind in " + fleet_path);
  }
  if (s.assets.empty()) throw std::invalid_argument("--assets: no asset to tune");
  recipe.push_back("--asset");
  recipe.push_back(s.assets.front());
  c.tune = cli::parse_tune_args(recipe, "unset");
  s.loops = c.tune.request.loop_ids;
  if (fleet) check_in_fleet(*fleet, s.assets, s.loops);
  return c;
}

}  // namespace sintonia::tuner::campaign
