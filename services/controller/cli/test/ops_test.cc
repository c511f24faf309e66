// Parsing and formatting of the operator commands (pure: no transport).
#include "sintonia/ops/ops.h"

#include <gtest/gtest.h>

#include <limits>
#include <sstream>

#include "sintonia/text/text.h"

namespace sintonia::ops {
namespace {

wire::GainState state_of(const std::string& asset, const std::string& loop, std::uint64_t version,
                         std::vector<double> values) {
  wire::GainState s;
  s.asset_id = asset;
  s.loop_id = loop;
  s.active.asset_id = asset;
  s.active.loop_id = loop;
  s.active.controller_class = wire::ControllerClass::CTRL_PI;
  s.active.version = version;
  s.active.hash = 0x00ab'cdef'0123'4567ULL;
  s.active.names = {"kp", "ki"};
  s.active.values = std::move(values);
  s.active_since_step = 1234;
  for (std::uint64_t v = 1; v <= version; ++v) s.history.push_back(v);
  return s;
}

std::string message_of(const std::vector<std::string>& args, bool rollback) {
  try {
    if (rollback) parse_rollback_args(args);
    else parse_gains_args(args);
  } catch (const UsageError& e) {
    return e.what();
  }
  return "";
}

TEST(OpsGainsArgs, DefaultsAndFlags) {
  const GainsOptions d = parse_gains_args({});
  EXPECT_TRUE(d.asset_id.empty());
  EXPECT_FALSE(d.history);
  EXPECT_FALSE(d.json);
  EXPECT_EQ(d.timeout_s, 5.0);
  const GainsOptions o = parse_gains_args({"--asset", "quad-a", "--loop", "rate", "--history", "--json", "--timeout", "1.5"});
  EXPECT_EQ(o.asset_id, "quad-a");
  EXPECT_EQ(o.loop_id, "rate");
  EXPECT_TRUE(o.history);
  EXPECT_TRUE(o.json);
  EXPECT_EQ(o.timeout_s, 1.5);
  EXPECT_TRUE(parse_gains_args({"--help"}).help);
}

TEST(OpsGainsArgs, ErrorsNameTheFlag) {
  EXPECT_EQ(message_of({"--timeout", "0"}, false), "--timeout must be a number of seconds in (0, 3600] (got '0')");
  EXPECT_EQ(message_of({"--timeout", "x"}, false), "--timeout must be a number of seconds in (0, 3600] (got 'x')");
  EXPECT_EQ(message_of({"--asset"}, false), "--asset needs a value");
  EXPECT_EQ(message_of({"--loop", "rate"}, false), "--loop needs --asset");
  EXPECT_EQ(message_of({"--bogus"}, false), "unknown argument '--bogus' (see --help)");
}

TEST(OpsRollbackArgs, RequiredFlagsAndVersion) {
  const RollbackOptions o = parse_rollback_args({"--asset", "a", "--loop", "l", "--to", "3"});
  EXPECT_EQ(o.asset_id, "a");
  EXPECT_EQ(o.loop_id, "l");
  EXPECT_EQ(o.to_version, 3u);
  EXPECT_FALSE(o.expected_version.has_value());
  EXPECT_EQ(parse_rollback_args({"--asset", "a", "--loop", "l", "--to", "3", "--expected", "7"}).expected_version, 7u);
  EXPECT_EQ(message_of({"--asset", "a", "--loop", "l", "--to", "1", "--expected", "0"}, true),
            "--expected must be an integer >= 1 (got '0')");
  EXPECT_EQ(message_of({"--loop", "l", "--to", "1"}, true), "--asset A is required");
  EXPECT_EQ(message_of({"--asset", "a", "--to", "1"}, true), "--loop L is required");
  EXPECT_EQ(message_of({"--asset", "a", "--loop", "l"}, true), "--to VERSION is required");
  EXPECT_EQ(message_of({"--asset", "a", "--loop", "l", "--to", "0"}, true), "--to must be an integer >= 1 (got '0')");
  EXPECT_EQ(message_of({"--asset", "a", "--loop", "l", "--to", "-1"}, true), "--to must be an integer >= 1 (got '-1')");
  EXPECT_EQ(message_of({"--asset", "a", "--loop", "l", "--to", "2x"}, true), "--to must be an integer >= 1 (got '2x')");
  EXPECT_TRUE(parse_rollback_args({"-h"}).help);
}

TEST(OpsFormat, DoublesRoundTripAndHashIsHex) {
  // The gains print as text::num writes doubles.
  EXPECT_EQ(text::num(0.1), "0.1");
  EXPECT_EQ(text::num(-2.5e-7), "-2.5e-07");
  EXPECT_EQ(std::stod(text::num(1.0 / 3.0)), 1.0 / 3.0);
  EXPECT_EQ(text::num(std::numeric_limits<double>::quiet_NaN()), "nan");
  EXPECT_EQ(format_hash(0x00abcdef01234567ULL), "0x00abcdef01234567");
}

TEST(OpsFormat, TextLinePerLoopSortedByKey) {
  std::map<std::string, wire::GainState> m;
  m["ups-1/v"] = state_of("ups-1", "v", 2, {0.5, 0.25});
  m["quad-a/rate"] = state_of("quad-a", "rate", 3, {0.1, 0.02});
  m["ups-1/v"].active_since_step = -1;
  m["ups-1/v"].staged_version = 3;
  std::ostringstream out;
  print_gain_states(out, m, true);
  EXPECT_EQ(out.str(),
            "quad-a/rate version=3 hash=0x00abcdef01234567 class=CTRL_PI kp=0.1 ki=0.02 since_step=1234 staged=none "
            "history=1,2,3\n"
            "ups-1/v version=2 hash=0x00abcdef01234567 class=CTRL_PI kp=0.5 ki=0.25 since_step=unknown staged=3 "
            "history=1,2\n");
  std::ostringstream brief;
  print_gain_states(brief, m, false);
  EXPECT_EQ(brief.str().find("history"), std::string::npos);
}

TEST(OpsFormat, JsonDocument) {
  std::map<std::string, wire::GainState> m;
  m["q/r\"x"] = state_of("q", "r\"x", 2, {0.5, std::numeric_limits<double>::infinity()});
  EXPECT_EQ(gain_states_json(m, true),
            R"({"loops":[{"asset_id":"q","loop_id":"r\"x","controller_class":"CTRL_PI","version":2,)"
            R"("hash":"0x00abcdef01234567","gains":{"kp":0.5,"ki":null},"names":["kp","ki"],"values":[0.5,null],)"
            R"("active_since_step":1234,"staged_version":null,"history":[1,2]}]})");
  EXPECT_EQ(gain_states_json({}, false), R"({"loops":[]})");
}

TEST(OpsFormat, TruncatedHistoryIsMarked) {
  // The controller publishes the last 64 versions: history 37..100 of version 100.
  wire::GainState s = state_of("q", "r", 100, {0.5, 0.25});
  s.history.erase(s.history.begin(), s.history.begin() + 36);
  ASSERT_EQ(s.history.size(), 64u);
  EXPECT_TRUE(history_truncated(s));
  EXPECT_FALSE(history_truncated(state_of("q", "r", 3, {0.5, 0.25})));
  std::ostringstream out;
  print_gain_states(out, {{"q/r", s}}, true);
  EXPECT_NE(out.str().find(" history=...,37,38,"), std::string::npos) << out.str();
  EXPECT_NE(out.str().find(",99,100\n"), std::string::npos) << out.str();
  const std::string j = gain_state_json(s, true);
  EXPECT_NE(j.find(R"("history":[37,38,)"), std::string::npos) << j;
  EXPECT_NE(j.find(R"(99,100],"history_truncated":true})"), std::string::npos) << j;
  EXPECT_EQ(gain_state_json(state_of("q", "r", 2, {0.5, 0.25}), true).find("history_truncated"), std::string::npos);
}

TEST(OpsModeArgs, AssetThenOptionalMode) {
  const ModeOptions q = parse_mode_args({"quad-1"});
  EXPECT_EQ(q.asset_id, "quad-1");
  EXPECT_FALSE(q.mode.has_value());
  const ModeOptions s = parse_mode_args({"quad-1", "stabilized", "--json", "--timeout", "2"});
  EXPECT_EQ(s.mode, wire::FlightMode::MODE_STABILIZED);
  EXPECT_TRUE(s.json);
  EXPECT_EQ(s.timeout_s, 2.0);
  EXPECT_EQ(parse_mode_args({"quad-1", "rate"}).mode, wire::FlightMode::MODE_RATE);
  EXPECT_EQ(parse_mode_args({"quad-1", "position"}).mode, wire::FlightMode::MODE_POSITION);
  EXPECT_TRUE(parse_mode_args({"--help"}).help);
  const auto message = [](const std::vector<std::string>& args) {
    try {
      parse_mode_args(args);
    } catch (const UsageError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(message({}), "ASSET is required");
  EXPECT_EQ(message({"quad-1", "acro"}), "MODE must be rate, stabilized or position (got 'acro')");
  EXPECT_EQ(message({"quad-1", "rate", "x"}), "unexpected argument 'x' (usage: sintonia mode ASSET [MODE])");
  EXPECT_EQ(message({"quad-1", "--fast"}), "unknown argument '--fast' (see --help)");
}

TEST(OpsModeOutcome, ExitCodesAndText) {
  wire::ModeState live;
  live.asset_id = "quad-1";
  live.mode = wire::FlightMode::MODE_STABILIZED;
  live.since_step = 1234;
  ModeOutcome query;
  query.asset_id = "quad-1";
  EXPECT_EQ(mode_exit_code(query), kExitRefused);  // no state: unknown asset or not a quadcopter
  query.live_after = live;
  EXPECT_EQ(mode_exit_code(query), kExitOk);
  std::ostringstream q;
  print_mode(q, query);
  EXPECT_EQ(q.str(), "quad-1: mode stabilized since step 1234\n");
  EXPECT_EQ(mode_json(query), R"({"ok":true,"asset_id":"quad-1","requested":null,"replied":false,"verified":false,)"
                              R"("live":{"mode":"stabilized","since_step":1234}})");

  ModeOutcome set;
  set.asset_id = "quad-1";
  set.requested = wire::FlightMode::MODE_STABILIZED;
  EXPECT_EQ(mode_exit_code(set), kExitTimeout);
  set.replied = true;
  set.reply.rep.status = wire::ReplyStatus::STATUS_OK;
  set.reply.effective_step = 1234;
  set.live_after = live;
  EXPECT_EQ(mode_exit_code(set), kExitTimeout);  // not confirmed on ModeState
  set.verified = true;
  EXPECT_EQ(mode_exit_code(set), kExitOk);
  std::ostringstream ok;
  print_mode(ok, set);
  EXPECT_EQ(ok.str(), "quad-1: mode stabilized, effective from step 1234\n");

  ModeOutcome refused = set;
  refused.asset_id = "cstr-1";
  refused.requested = wire::FlightMode::MODE_RATE;
  refused.reply.rep.status = wire::ReplyStatus::STATUS_REJECTED;
  refused.reply.rep.reason = "asset 'cstr-1' has no flight modes";
  refused.reply.effective_step = -1;
  refused.live_after.reset();
  EXPECT_EQ(mode_exit_code(refused), kExitRefused);
  std::ostringstream r;
  print_mode(r, refused);
  EXPECT_EQ(r.str(), "cstr-1: mode rate refused (STATUS_REJECTED): asset 'cstr-1' has no flight modes\n");
  EXPECT_EQ(mode_text(static_cast<wire::FlightMode>(9)), "UNKNOWN(9)");
}

TEST(OpsSelection, AssetAndLoopFilter) {
  GainsOptions o;
  const auto s = state_of("quad-a", "rate", 1, {1, 2});
  EXPECT_TRUE(selected(o, s));
  o.asset_id = "quad-a";
  EXPECT_TRUE(selected(o, s));
  o.loop_id = "angle";
  EXPECT_FALSE(selected(o, s));
  o.asset_id = "quad-b";
  o.loop_id.clear();
  EXPECT_FALSE(selected(o, s));
}

TEST(OpsRollbackOutcome, ExitCodesAndText) {
  RollbackOutcome o;
  o.asset_id = "quad-a";
  o.loop_id = "rate";
  o.target_version = 1;
  o.previous_version = 3;
  EXPECT_EQ(rollback_exit_code(o), kExitTimeout);  // no reply
  o.replied = true;
  o.reply.rep.status = wire::ReplyStatus::STATUS_OK;
  o.reply.active_version = 4;
  o.reply.effective_step = 900;
  EXPECT_EQ(rollback_exit_code(o), kExitTimeout);  // OK but the live state never confirmed it
  o.verified = true;
  o.live_after = state_of("quad-a", "rate", 4, {0.1, 0.02});
  EXPECT_EQ(rollback_exit_code(o), kExitOk);
  std::ostringstream ok;
  print_rollback(ok, o);
  EXPECT_EQ(ok.str(), "quad-a/rate: rolled back to version 1 as version 4, effective from step 900 (live: kp=0.1 ki=0.02)\n");

  o.reply.rep.status = wire::ReplyStatus::STATUS_NOT_FOUND;
  o.reply.rep.reason = "target_version must be a committed version";
  o.live_after = state_of("quad-a", "rate", 3, {0.1, 0.02});
  EXPECT_EQ(rollback_exit_code(o), kExitRefused);
  std::ostringstream refused;
  print_rollback(refused, o);
  EXPECT_EQ(refused.str(),
            "quad-a/rate: rollback to version 1 refused (STATUS_NOT_FOUND): target_version must be a committed "
            "version; live version still 3\n");
  const std::string j = rollback_json(o);
  EXPECT_NE(j.find(R"("ok":false)"), std::string::npos) << j;
  EXPECT_NE(j.find(R"("status":"STATUS_NOT_FOUND")"), std::string::npos) << j;
  EXPECT_NE(j.find(R"("live":{"asset_id":"quad-a")"), std::string::npos) << j;
}

TEST(OpsEnumName, KnownAndOutOfRange) {
  EXPECT_EQ(enum_name(wire::ReplyStatus::STATUS_UNAUTHORIZED), "STATUS_UNAUTHORIZED");
  EXPECT_EQ(enum_name(static_cast<wire::ReplyStatus>(42)), "UNKNOWN(42)");
}

}  // namespace
}  // namespace sintonia::ops
