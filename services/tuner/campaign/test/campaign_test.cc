// `sintonia campaign`'s decisions: the plan, the failure budget, the rollbacks, the journal and a
// resume from it, the report and the flags, against exact outcomes.
#include "sintonia/campaign/campaign.h"
#include "sintonia/campaign/campaign_args.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>

namespace sintonia::tuner::campaign {
namespace {

using V = std::vector<std::string>;

V assets(int n) {
  V out;
  for (int i = 1; i <= n; ++i) out.push_back("a" + std::to_string(i));
  return out;
}

Settings settings(int n, int wave_size, int budget, bool rollback = false) {
  Settings s;
  s.id = "c";
  s.assets = assets(n);
  s.wave_size = wave_size;
  s.failure_budget = budget;
  s.rollback_failing_wave = rollback;
  s.loops = {"rate"};
  return s;
}

std::vector<V> waves_of(const Campaign& c) {
  std::vector<V> out;
  for (const auto& w : c.waves()) out.push_back(w.assets);
  return out;
}

wire::GainSet gains(const std::string& asset, std::uint64_t version, double kp) {
  wire::GainSet g;
  g.asset_id = asset;
  g.loop_id = "rate";
  g.version = version;
  g.hash = 0xabcdef0123456789ull;
  g.names = {"kp"};
  g.values = {kp};
  return g;
}

// The result of `job`: DONE commits the rate loop as version 2 (kp 0.05 -> 0.09).
wire::JobResult result(const std::string& job, const std::string& asset, wire::JobPhase phase,
                       const std::string& reason = "") {
  wire::JobResult r;
  r.job_id = job;
  r.asset_id = asset;
  r.loop_id = "rate";
  r.final_phase = phase;
  r.reason = reason;
  const bool done = phase == wire::JobPhase::PHASE_DONE;
  r.old_gains = gains(asset, 1, 0.05);
  r.new_gains = done ? gains(asset, 2, 0.09) : r.old_gains;
  r.jmr_before = 2.5e-3;
  r.jmr_after = done ? 1.5e-5 : std::numeric_limits<double>::quiet_NaN();
  r.jmr_predicted = r.jvr = r.condition_number = std::numeric_limits<double>::quiet_NaN();
  r.figures = {{"rate.active_version", done ? 2.0 : 1.0}, {"rate.committed", done ? 1.0 : 0.0}};
  r.report_path = "/r/" + job;
  return r;
}

// Runs every wave with the assets in `failing` failing; stops where the verdict says. Returns the
// verdicts.
std::vector<Verdict> run(Campaign& c, const V& failing) {
  std::vector<Verdict> out;
  for (const Wave& w : c.waves()) {
    for (const auto& a : w.assets) {
      const std::string job = c.start(a, w.index);
      const bool fail = std::find(failing.begin(), failing.end(), a) != failing.end();
      c.finish(result(job, a, fail ? wire::JobPhase::PHASE_FAILED : wire::JobPhase::PHASE_DONE, fail ? "bad" : ""));
    }
    out.push_back(c.end_wave(w));
    if (out.back().stop) break;
  }
  return out;
}

const AssetRecord& rec(const Campaign& c, const std::string& asset) {
  for (const auto& r : c.records())
    if (r.asset == asset) return r;
  throw std::logic_error(asset);
}

std::string error_of(Settings s) {
  try {
    Campaign c(std::move(s), {});
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(CampaignPlan, CanaryAloneThenWavesOfTheRestInOrder) {
  const Campaign c(settings(10, 3, 0), {});
  EXPECT_EQ(waves_of(c), (std::vector<V>{{"a1"}, {"a2", "a3", "a4"}, {"a5", "a6", "a7"}, {"a8", "a9", "a10"}}));
  EXPECT_TRUE(c.waves()[0].canary);
  EXPECT_FALSE(c.waves()[1].canary);
  EXPECT_EQ(c.waves()[3].index, 3);
}

TEST(CampaignPlan, ANamedCanaryLeavesItsPlaceInTheWaves) {
  Settings s = settings(6, 4, 0);
  s.canary = "a3";
  const Campaign c(s, {});
  EXPECT_EQ(waves_of(c), (std::vector<V>{{"a3"}, {"a1", "a2", "a4", "a5"}, {"a6"}}));
}

TEST(CampaignPlan, BadSettingsNameTheFlag) {
  Settings s = settings(3, 1, 0);
  s.canary = "zz";
  EXPECT_EQ(error_of(s), "--canary 'zz' is not one of the campaign's assets");
  s = settings(3, 0, 0);
  EXPECT_EQ(error_of(s), "--wave-size must be >= 1 (got 0)");
  s = settings(3, 1, -1);
  EXPECT_EQ(error_of(s), "--failure-budget must be >= 0 (got -1)");
  s = settings(2, 1, 0);
  s.assets = {"a1", "a2", "a1"};
  EXPECT_EQ(error_of(s), "--assets: asset 'a1' given twice");
  s.assets = {};
  EXPECT_EQ(error_of(s), "--assets: no asset to tune");
}

TEST(CampaignBudget, AFailureWithinTheBudgetGoesOnTheNextOneStopsAndRollsTheWaveBack) {
  Campaign c(settings(10, 3, 1, true), {});
  const auto verdicts = run(c, {"a3", "a6"});
  ASSERT_EQ(verdicts.size(), 3u);  // the canary, wave 1 (a3: within the budget), wave 2 (a6: spent)
  EXPECT_FALSE(verdicts[0].stop);
  EXPECT_FALSE(verdicts[1].stop);
  EXPECT_TRUE(verdicts[2].stop);
  EXPECT_EQ(verdicts[2].roll_back, (V{"a5", "a7"}));
  EXPECT_EQ(verdicts[2].why, "failure budget spent in wave 2: 2 failed (a3, a6), budget 1");
  EXPECT_EQ(c.failures(), 2);
  EXPECT_EQ(rec(c, "a8").outcome, Outcome::kNotStarted);
  EXPECT_EQ(rec(c, "a4").outcome, Outcome::kDone);
  EXPECT_EQ(exit_code(c), 1);
}

TEST(CampaignBudget, AFailedCanaryStopsAtOnceWithNothingToRollBack) {
  Campaign c(settings(4, 2, 0, true), {});
  const auto verdicts = run(c, {"a1"});
  ASSERT_EQ(verdicts.size(), 1u);
  EXPECT_TRUE(verdicts[0].stop);
  EXPECT_TRUE(verdicts[0].roll_back.empty());
  EXPECT_EQ(verdicts[0].why, "failure budget spent in wave 0 (the canary): 1 failed (a1), budget 0");
  EXPECT_EQ(rec(c, "a2").outcome, Outcome::kNotStarted);
}

TEST(CampaignBudget, WithoutTheRollbackFlagTheFailingWaveKeepsItsGains) {
  Campaign c(settings(4, 3, 0), {});
  const auto verdicts = run(c, {"a3"});
  ASSERT_EQ(verdicts.size(), 2u);
  EXPECT_TRUE(verdicts[1].stop);
  EXPECT_TRUE(verdicts[1].roll_back.empty());
}

TEST(CampaignBudget, EveryAssetDoneExitsZeroAndFailuresWithinTheBudgetOne) {
  Campaign all(settings(4, 2, 0), {});
  run(all, {});
  EXPECT_EQ(exit_code(all), 0);
  EXPECT_TRUE(all.stopped().empty());
  Campaign some(settings(4, 2, 1), {});
  const auto verdicts = run(some, {"a2"});
  EXPECT_EQ(verdicts.size(), 3u);
  EXPECT_EQ(rec(some, "a4").outcome, Outcome::kDone);
  EXPECT_EQ(exit_code(some), 1);
}

TEST(CampaignBudget, AJobWithoutResultStopsTheCampaignWithoutRollbackAndExitsThree) {
  Campaign c(settings(4, 3, 5, true), {});
  c.finish(result(c.start("a1", 0), "a1", wire::JobPhase::PHASE_DONE));
  ASSERT_FALSE(c.end_wave(c.waves()[0]).stop);
  c.finish(result(c.start("a2", 1), "a2", wire::JobPhase::PHASE_DONE));
  c.start("a3", 1);
  c.timed_out("a3", "no JobResult within 60 s");
  c.finish(result(c.start("a4", 1), "a4", wire::JobPhase::PHASE_DONE));
  const Verdict v = c.end_wave(c.waves()[1]);
  EXPECT_TRUE(v.stop);
  EXPECT_TRUE(v.roll_back.empty());
  EXPECT_EQ(v.why, "a job of wave 1 gave no result in time");
  EXPECT_EQ(rec(c, "a3").result.reason, "no JobResult within 60 s");
  EXPECT_EQ(exit_code(c), 3);
}

TEST(CampaignRollback, CommittedLoopsReturnToTheirPreCampaignVersions) {
  Settings s = settings(2, 1, 0, true);
  s.loops = {"rate", "angle", "velocity"};
  Campaign c(s, {});
  wire::JobResult r = result(c.start("a1", 0), "a1", wire::JobPhase::PHASE_DONE);
  r.figures = {{"rate.active_version", 7}, {"rate.committed", 1}, {"angle.active_version", 3},
               {"angle.committed", 0}, {"velocity.active_version", 5}, {"velocity.committed", 1}};
  c.finish(r);
  const std::map<std::string, wire::GainSet> pre{{"a1/rate", gains("a1", 6, 0.05)}, {"a1/angle", gains("a1", 3, 3.0)}};
  std::vector<std::string> problems;
  const auto steps = c.rollback_steps("a1", pre, problems);
  ASSERT_EQ(steps.size(), 1u);
  EXPECT_EQ(steps[0].asset, "a1");
  EXPECT_EQ(steps[0].loop, "rate");
  EXPECT_EQ(steps[0].expected_version, 7u);
  EXPECT_EQ(steps[0].target_version, 6u);
  EXPECT_EQ(problems, (V{"a1/velocity: no gain state from before the campaign"}));
  c.rolled_back("a1", true, "rate v7 -> values of v6");
  EXPECT_EQ(rec(c, "a1").outcome, Outcome::kRolledBack);
  EXPECT_EQ(exit_code(c), 1);
}

TEST(CampaignJournal, ALineReadsBackAsItsRecord) {
  Campaign c(settings(2, 1, 0), {});
  const std::string line = c.finish(result(c.start("a1", 0), "a1", wire::JobPhase::PHASE_DONE));
  ASSERT_EQ(line.back(), '\n');
  EXPECT_EQ(line.find('\n'), line.size() - 1);
  const Journal j = parse_journal(line);
  ASSERT_EQ(j.records.size(), 1u);
  const AssetRecord& r = j.records[0];
  EXPECT_EQ(r.asset, "a1");
  EXPECT_EQ(r.wave, 0);
  EXPECT_EQ(r.attempt, 1);
  EXPECT_EQ(r.outcome, Outcome::kDone);
  EXPECT_EQ(r.result.job_id, "c-a1-1");
  EXPECT_EQ(r.result.final_phase, wire::JobPhase::PHASE_DONE);
  EXPECT_EQ(r.result.new_gains.version, 2u);
  EXPECT_EQ(r.result.new_gains.hash, 0xabcdef0123456789ull);
  EXPECT_EQ(r.result.new_gains.names, (V{"kp"}));
  EXPECT_EQ(r.result.new_gains.values, (std::vector<double>{0.09}));
  EXPECT_EQ(r.result.jmr_after, 1.5e-5);
  EXPECT_TRUE(std::isnan(r.result.jvr));
  ASSERT_EQ(r.result.figures.size(), 2u);
  EXPECT_EQ(r.result.figures[1].name, "rate.committed");
  EXPECT_EQ(r.result.report_path, "/r/c-a1-1");
  EXPECT_EQ(j.valid_bytes, line.size());
}

TEST(CampaignJournal, ATornLastLineIsCutAndABadLineIsNamed) {
  Campaign c(settings(2, 1, 0), {});
  const std::string line = c.finish(result(c.start("a1", 0), "a1", wire::JobPhase::PHASE_DONE));
  const Journal torn = parse_journal(line + line.substr(0, 40));
  EXPECT_EQ(torn.records.size(), 1u);
  EXPECT_EQ(torn.valid_bytes, line.size());
  const auto error = [](const std::string& text) {
    try {
      parse_journal(text);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(error(line + "{oops\n"), "LINE 2: not a JSON object");
  std::string other = line;
  other.replace(other.find("\"outcome\":\"DONE\""), 16, "\"outcome\":\"MAYBE\"");
  EXPECT_EQ(error(other), "LINE 1: outcome must be DONE, FAILED or ROLLED_BACK");
  std::string foreign = line;
  foreign.replace(foreign.find("\"asset\":\"a1\""), 12, "\"asset\":\"a2\"");
  EXPECT_EQ(error(foreign), "LINE 1: the result is of asset 'a1', the line of 'a2'");
}

TEST(CampaignResume, DoneAssetsAreSkippedTheOthersRunAgainWithTheirNextAttempt) {
  Campaign first(settings(6, 2, 0, true), {});
  std::string journal;
  for (const Wave& w : first.waves()) {
    for (const auto& a : w.assets) {
      const std::string job = first.start(a, w.index);
      const bool fail = a == "a3";
      journal += first.finish(result(job, a, fail ? wire::JobPhase::PHASE_FAILED : wire::JobPhase::PHASE_DONE));
    }
    const Verdict v = first.end_wave(w);
    if (!v.stop) continue;
    for (const auto& a : v.roll_back) journal += first.rolled_back(a, true, "rolled back");
    break;
  }
  // The canary a1 DONE; wave 1 a2 DONE then rolled back, a3 FAILED; a4..a6 not started.
  ASSERT_EQ(rec(first, "a2").outcome, Outcome::kRolledBack);
  const Campaign again(settings(6, 2, 0, true), parse_journal(journal));
  EXPECT_EQ(waves_of(again), (std::vector<V>{{"a2", "a3"}, {"a4", "a5"}, {"a6"}}));
  EXPECT_FALSE(again.waves()[0].canary);
  EXPECT_TRUE(rec(again, "a1").from_journal);
  EXPECT_EQ(rec(again, "a1").outcome, Outcome::kDone);
  EXPECT_EQ(rec(again, "a1").result.job_id, "c-a1-1");
  EXPECT_EQ(rec(again, "a2").outcome, Outcome::kNotStarted);
  EXPECT_FALSE(rec(again, "a2").from_journal);
  Campaign resumed(settings(6, 2, 0, true), parse_journal(journal));
  EXPECT_EQ(resumed.start("a2", 0), "c-a2-2");
  EXPECT_EQ(resumed.start("a4", 1), "c-a4-1");
}

TEST(CampaignReport, NamesEachAssetsOutcomeReasonGainsAndFigures) {
  Settings s = settings(3, 1, 0, true);
  Campaign c(s, {});
  c.finish(result(c.start("a1", 0), "a1", wire::JobPhase::PHASE_DONE));
  c.end_wave(c.waves()[0]);
  c.finish(result(c.start("a2", 1), "a2", wire::JobPhase::PHASE_FAILED, "amplitude 1 > max | 0.5"));
  c.end_wave(c.waves()[1]);
  const json::Json j = report_json(c);
  EXPECT_EQ(j["campaign"], "c");
  EXPECT_EQ(j["canary"], "a1");
  EXPECT_EQ(j["failures"], 1);
  EXPECT_EQ(j["stopped"], "failure budget spent in wave 1: 1 failed (a2), budget 0");
  EXPECT_EQ(j["exit_code"], 1);
  ASSERT_EQ(j["assets"].size(), 3u);
  const json::Json& a1 = j["assets"][0];
  EXPECT_EQ(a1["outcome"], "DONE");
  EXPECT_EQ(a1["final_phase"], "PHASE_DONE");
  EXPECT_EQ(a1["old_gains"]["values"]["kp"], 0.05);
  EXPECT_EQ(a1["new_gains"]["version"], 2);
  EXPECT_EQ(a1["jmr_after"], 1.5e-5);
  EXPECT_EQ(a1["report_path"], "/r/c-a1-1");
  const json::Json& a2 = j["assets"][1];
  EXPECT_EQ(a2["outcome"], "FAILED");
  EXPECT_EQ(a2["reason"], "amplitude 1 > max | 0.5");
  EXPECT_TRUE(a2["jmr_after"].is_null());
  EXPECT_EQ(j["assets"][2], (json::Json{{"asset", "a3"}, {"wave", -1}, {"outcome", "NOT_STARTED"}, {"from_journal", false}}));
  EXPECT_EQ(report_markdown(c),
            "# Campaign c\n\n"
            "Canary a1, waves of 1, failure budget 0, the failing wave rolled back.\n\n"
            "Stopped: failure budget spent in wave 1: 1 failed (a2), budget 0; 1 failure.\n\n"
            "| asset | wave | outcome | final phase | reason | gains before | gains after | J before | J after | report "
            "| rollback |\n"
            "|---|---|---|---|---|---|---|---|---|---|---|\n"
            "| a1 | 0 | DONE | PHASE_DONE |  | v1 kp=0.05 | v2 kp=0.09 | 0.0025 | 1.5e-05 | /r/c-a1-1 |  |\n"
            "| a2 | 1 | FAILED | PHASE_FAILED | amplitude 1 > max \\| 0.5 | v1 kp=0.05 | v1 kp=0.05 | 0.0025 |  | "
            "/r/c-a2-1 |  |\n"
            "| a3 |  | NOT_STARTED |  |  |  |  |  |  |  |  |\n");
}

// ---------------------------------------------------------------- flags

std::string write_temp(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + name;
  std::ofstream(path) << text;
  return path;
}

const V kRecipe{"--loop", "rate", "--class", "p", "--reference", "quadcopter_rate", "--policy", "guarded"};

V with_recipe(V flags) {
  flags.insert(flags.end(), kRecipe.begin(), kRecipe.end());
  return flags;
}

std::string args_error(const V& args) {
  try {
    parse_campaign_args(args, "c");
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(CampaignArgs, TakesItsFlagsAndHandsTheRecipeToTune) {
  const CampaignArgs a = parse_campaign_args(
      with_recipe({"--assets", "q1,q2, q3", "--canary", "q2", "--wave-size", "3", "--failure-budget", "1",
                   "--rollback-failing-wave", "--journal", "j.log", "--report", "out", "--id", "camp", "--json",
                   "--wait-s", "40"}),
      "default");
  EXPECT_EQ(a.settings.assets, (V{"q1", "q2", "q3"}));
  EXPECT_EQ(a.settings.canary, "q2");
  EXPECT_EQ(a.settings.wave_size, 3);
  EXPECT_EQ(a.settings.failure_budget, 1);
  EXPECT_TRUE(a.settings.rollback_failing_wave);
  EXPECT_EQ(a.settings.id, "camp");
  EXPECT_EQ(a.settings.loops, (V{"rate"}));
  EXPECT_EQ(a.journal_path, "j.log");
  EXPECT_EQ(a.report_dir, "out");
  EXPECT_TRUE(a.json);
  EXPECT_EQ(a.tune.wait_s, 40.0);
  EXPECT_EQ(a.tune.request.policy, wire::ApplyPolicy::APPLY_GUARDED_TRIAL);
  EXPECT_EQ(a.tune.request.reference_model.kind, wire::ReferenceModelKind::REF_QUADCOPTER_RATE);
  const CampaignArgs d = parse_campaign_args(with_recipe({"--assets", "q1"}), "default");
  EXPECT_EQ(d.settings.id, "default");
  EXPECT_EQ(d.settings.wave_size, 5);
  EXPECT_EQ(d.settings.failure_budget, 0);
  EXPECT_FALSE(d.settings.rollback_failing_wave);
}

TEST(CampaignArgs, KindSelectsThePlantsOfThatKindInFileOrder) {
  const std::string fleet = write_temp("campaign_fleet.conf",
                                       "[plant q1]\nkind = quadcopter\n[plant u1]\nkind = ups\n[plant q2]\nkind = quadcopter\n"
                                       "[loop q1 rate]\nstructure = p\n[loop q2 rate]\nstructure = p\n");
  const CampaignArgs a = parse_campaign_args(with_recipe({"--kind", "quadcopter", "--fleet", fleet}), "c");
  EXPECT_EQ(a.settings.assets, (V{"q1", "q2"}));
  EXPECT_EQ(args_error(with_recipe({"--kind", "ups", "--fleet", fleet})),
            "--fleet " + fleet + ": asset 'u1' has no [loop u1 rate]");
  EXPECT_EQ(args_error(with_recipe({"--kind", "cstr", "--fleet", fleet})), "--kind cstr: no [plant] of that kind in " + fleet);
  EXPECT_EQ(args_error(with_recipe({"--kind", "quadcopter"})), "--kind needs --fleet FILE");
  EXPECT_EQ(args_error(with_recipe({"--assets", "q1,q9", "--fleet", fleet})),
            "--fleet " + fleet + ": asset 'q9' has no [loop q9 rate]");
}

TEST(CampaignArgs, BadFlagsAreNamed) {
  EXPECT_EQ(args_error(kRecipe), "--assets A,B,C or --kind KIND is required");
  EXPECT_EQ(args_error(with_recipe({"--assets", "q1", "--kind", "ups"})), "--assets and --kind: give one of them");
  EXPECT_EQ(args_error(with_recipe({"--assets", "q1", "--asset", "q1"})),
            "--asset: a campaign names its assets with --assets or --kind");
  EXPECT_EQ(args_error(with_recipe({"--assets", "q1", "--job-id", "j"})),
            "--job-id: a campaign names its jobs ID-ASSET-ATTEMPT (--id)");
  EXPECT_EQ(args_error(with_recipe({"--assets", "q1", "--wave-size", "0"})), "--wave-size must be an integer >= 1 (got 0)");
  EXPECT_EQ(args_error(with_recipe({"--assets", "q1", "--failure-budget", "1.5"})),
            "--failure-budget must be an integer >= 0 (got 1.5)");
  EXPECT_EQ(args_error({"--assets", "q1", "--loop", "rate", "--class", "p"}), "--reference KIND is required");
  EXPECT_EQ(args_error(with_recipe({"--assets", "q1", "--bogus"})), "unknown flag --bogus");
}

TEST(CampaignArgs, HelpListsTheCampaignFlagsAndCompletionAddsTheRecipes) {
  const CampaignArgs h = parse_campaign_args({"--help"}, "c");
  ASSERT_TRUE(h.help);
  EXPECT_NE(h.help->find("--failure-budget"), std::string::npos);
  EXPECT_NE(h.help->find("sintonia tune --help"), std::string::npos);
  const CampaignArgs w = parse_campaign_args({"--complete-words"}, "c");
  ASSERT_TRUE(w.help);
  EXPECT_NE(w.help->find("--wave-size\n"), std::string::npos);
  EXPECT_NE(w.help->find("--reference\n"), std::string::npos);
}

}  // namespace
}  // namespace sintonia::tuner::campaign
