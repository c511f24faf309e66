#include "sintonia/ops/ops.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <sstream>

#include "sintonia/cli_args/cli_args.h"
#include "sintonia/json/json.h"
#include "sintonia/text/text.h"
#include "sintonia/gain_text/gain_text.h"

namespace sintonia::ops {

namespace {

constexpr const char* kGainsDescription =
    "Prints the live gain set of every loop (or of the one asked for), as the controllers publish it on\n"
    "the GainState topic (a late joiner receives the current state of each loop).";
constexpr const char* kGainsFooter = R"(examples:
  sintonia gains --vendor cyclone --domain 7
  sintonia gains --asset quad-a --loop rate --history
  sintonia gains --json | jq '.loops[] | {loop_id, version}'

exit codes: 0 printed; 1 the given asset/loop sent no gain state within the timeout (unknown);
            2 usage or transport error; 3 no gain state at all within the timeout
)";

constexpr const char* kRollbackDescription =
    "Returns a loop to the gains of a committed version. The controller commits them as a new version\n"
    "(versions only grow), applied at a sample boundary. The request names the live version read from\n"
    "the GainState topic as its expected version, so a concurrent change is refused as stale; the live\n"
    "state is read again afterwards to confirm the change (or, on refusal, that nothing changed).";
constexpr const char* kRollbackFooter = R"(examples:
  sintonia gains --asset quad-a --loop rate --history      # see the committed versions
  sintonia rollback --asset quad-a --loop rate --to 1
  sintonia rollback --asset ups-1 --loop voltage --to 3 --identity operator-alice --security /etc/sintonia/security --json

exit codes: 0 rolled back (and confirmed on the GainState topic); 1 refused (unknown loop or
            version, unauthorized requester, stale version...: the reply's status and reason are
            printed); 2 usage or transport error; 3 timeout (no gain state/service/reply, or the
            live state did not confirm the reply)
)";

constexpr const char* kModeDescription =
    "Prints or sets the flight mode of a quadcopter roll cascade (thesis 000 §3.1): the external reference\n"
    "drives the rate loop (rate), the angle loop (stabilized) or the velocity loop (position); the levels\n"
    "outside it are not run and their samples say so. The switch happens at a sample boundary and is\n"
    "bumpless (an outer level resumes from the reference its inner level was using). The live mode is read\n"
    "from the ModeState topic (a late joiner receives it), and read again after a switch to confirm it\n"
    "(or, on refusal, that nothing changed).";
constexpr const char* kModeFooter = R"(examples:
  sintonia mode quad-1                      # the live mode and the step it runs from
  sintonia mode quad-1 stabilized
  sintonia mode quad-1 position --json --vendor cyclone --domain 7

exit codes: 0 printed / switched (and confirmed on the ModeState topic); 1 refused (unknown asset,
            not a quadcopter, bad mode: the reply's status and reason are printed), or no mode state
            for the asset within the timeout; 2 usage or transport error; 3 timeout (no service or
            reply, or the live state did not confirm the switch)
)";

double parse_timeout(const std::string& v) {
  double t = 0;
  const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), t);
  if (ec != std::errc() || end != v.data() + v.size() || !std::isfinite(t) || t <= 0 || t > 3600) {
    throw UsageError("--timeout must be a number of seconds in (0, 3600] (got '" + v + "')");
  }
  return t;
}

std::uint64_t parse_version(const std::string& flag, const std::string& v) {
  std::uint64_t n = 0;
  const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), n);
  if (ec != std::errc() || end != v.data() + v.size() || n < 1) {
    throw UsageError(flag + " must be an integer >= 1 (got '" + v + "')");
  }
  return n;
}

// A flag whose value must not be empty.
CLI::Option* add_text(CLI::App& app, const std::string& flag, std::string& into, const std::string& help) {
  return app.add_option_function<std::string>(
      flag,
      [&into, flag](const std::string& v) {
        if (v.empty()) throw UsageError(flag + " must not be empty");
        into = v;
      },
      help);
}

void add_timeout(CLI::App& app, double& into, const std::string& what) {
  app.add_option_function<std::string>(
         "--timeout", [&into](const std::string& v) { into = parse_timeout(v); },
         "seconds to wait for " + what + " (default 5)")
      ->type_name("S");
}

// Parses `args` on `app` (with `more` flags); nullopt to run, else the text to print.
std::optional<std::string> parse(CLI::App& app, const std::vector<std::string>& args, const MoreFlags& more,
                                 const cli_args::Wording& wording = cli_args::kArgumentWording) {
  if (more) more(app);
  std::ostringstream printed;
  try {
    if (cli_args::parse(app, args, wording, printed) == cli_args::Parsed::kPrinted) return printed.str();
  } catch (const UsageError&) {
    throw;
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  return std::nullopt;
}

}  // namespace

GainsOptions parse_gains_args(const std::vector<std::string>& args, const MoreFlags& more) {
  GainsOptions o;
  CLI::App app(kGainsDescription, "sintonia gains");
  cli_args::describe(app, "sintonia-gains", "[--asset A] [--loop L] [--history] [--json] [--timeout S] [transport flags]",
                     kGainsFooter);
  add_text(app, "--asset", o.asset_id, "only this asset's loops")->type_name("A");
  add_text(app, "--loop", o.loop_id, "only this loop (needs --asset)")->type_name("L");
  app.add_flag("--history", o.history, "also print the committed versions, oldest first");
  app.add_flag("--json", o.json, "print one JSON document {\"loops\":[...]} instead of one line per loop");
  add_timeout(app, o.timeout_s, "the gain states");
  if ((o.help = parse(app, args, more))) return o;
  if (!o.loop_id.empty() && o.asset_id.empty()) throw UsageError("--loop needs --asset");
  return o;
}

RollbackOptions parse_rollback_args(const std::vector<std::string>& args, const MoreFlags& more) {
  RollbackOptions o;
  bool have_to = false;
  CLI::App app(kRollbackDescription, "sintonia rollback");
  cli_args::describe(app, "sintonia-rollback",
                     "--asset A --loop L --to VERSION [--expected V] [--json] [--timeout S] "
                     "[transport flags]",
                     kRollbackFooter);
  add_text(app, "--asset", o.asset_id, "the asset (required)")->type_name("A");
  add_text(app, "--loop", o.loop_id, "the loop (required)")->type_name("L");
  app.add_option_function<std::string>(
         "--to",
         [&](const std::string& v) {
           o.to_version = parse_version("--to", v);
           have_to = true;
         },
         "the committed version to return to, >= 1 (required)")
      ->type_name("VERSION");
  app.add_option_function<std::string>(
         "--expected", [&o](const std::string& v) { o.expected_version = parse_version("--expected", v); },
         "send V as the expected live version instead of the one just read (for scripts\n"
         "that checked the state earlier: refused as stale when the loop has moved on)")
      ->type_name("V");
  app.add_flag("--json", o.json, "print one JSON document instead of text");
  add_timeout(app, o.timeout_s, "each of: the gain state, the service, the reply");
  if ((o.help = parse(app, args, more))) return o;
  if (o.asset_id.empty()) throw UsageError("--asset A is required");
  if (o.loop_id.empty()) throw UsageError("--loop L is required");
  if (!have_to) throw UsageError("--to VERSION is required");
  return o;
}

ModeOptions parse_mode_args(const std::vector<std::string>& args, const MoreFlags& more) {
  ModeOptions o;
  std::string mode;
  CLI::App app(kModeDescription, "sintonia mode");
  cli_args::describe(app, "sintonia-mode",
                     "ASSET [rate|stabilized|position] [--json] [--timeout S] [transport flags]",
                     kModeFooter);
  app.add_option("ASSET", o.asset_id, "the asset (required)");
  app.add_option("MODE", mode, "rate, stabilized or position; without it the live mode is printed");
  app.add_flag("--json", o.json, "print one JSON document instead of text");
  add_timeout(app, o.timeout_s, "each of: the mode state, the service, the reply");
  const cli_args::Wording wording{cli_args::kArgumentWording.unknown_flag,
                                  "unexpected argument '{}' (usage: sintonia mode ASSET [MODE])"};
  if ((o.help = parse(app, args, more, wording))) return o;
  if (o.asset_id.empty()) throw UsageError("ASSET is required");
  if (!mode.empty()) {
    if (mode == "rate") o.mode = wire::FlightMode::MODE_RATE;
    else if (mode == "stabilized") o.mode = wire::FlightMode::MODE_STABILIZED;
    else if (mode == "position") o.mode = wire::FlightMode::MODE_POSITION;
    else throw UsageError("MODE must be rate, stabilized or position (got '" + mode + "')");
  }
  return o;
}

std::string mode_text(wire::FlightMode mode) {
  switch (mode) {
    case wire::FlightMode::MODE_RATE: return "rate";
    case wire::FlightMode::MODE_STABILIZED: return "stabilized";
    case wire::FlightMode::MODE_POSITION: return "position";
  }
  return "UNKNOWN(" + std::to_string(static_cast<long long>(mode)) + ")";
}

int mode_exit_code(const ModeOutcome& o) {
  if (!o.requested) return o.live_after ? kExitOk : kExitRefused;
  if (!o.replied) return kExitTimeout;
  if (o.reply.rep.status != wire::ReplyStatus::STATUS_OK) return kExitRefused;
  return o.verified ? kExitOk : kExitTimeout;
}

void print_mode(std::ostream& out, const ModeOutcome& o) {
  if (!o.requested) {
    if (!o.live_after) {
      out << o.asset_id << ": no mode state (unknown asset, or not a quadcopter cascade)\n";
      return;
    }
    out << o.asset_id << ": mode " << mode_text(o.live_after->mode);
    if (o.live_after->since_step >= 0) out << " since step " << o.live_after->since_step;
    else out << " (the loop has not stepped yet)";
    out << "\n";
    return;
  }
  if (!o.replied) {
    out << o.asset_id << ": no reply to the switch to mode " << mode_text(*o.requested) << "\n";
    return;
  }
  if (o.reply.rep.status == wire::ReplyStatus::STATUS_OK) {
    out << o.asset_id << ": mode " << mode_text(*o.requested);
    if (o.reply.effective_step >= 0) out << ", effective from step " << o.reply.effective_step;
    else out << " (the loop is not stepping: taken at its next sample)";
    if (!o.verified) out << "; the live state does not show it yet";
    out << "\n";
    return;
  }
  out << o.asset_id << ": mode " << mode_text(*o.requested) << " refused (" << enum_name(o.reply.rep.status)
      << "): " << o.reply.rep.reason;
  if (o.live_after) out << "; live mode " << (o.verified ? "still " : "now ") << mode_text(o.live_after->mode);
  out << "\n";
}

std::string mode_json(const ModeOutcome& o) {
  json::Json j{{"ok", mode_exit_code(o) == kExitOk},
               {"asset_id", o.asset_id},
               {"requested", o.requested ? json::Json(mode_text(*o.requested)) : json::Json()},
               {"replied", o.replied}};
  if (o.replied) {
    j["status"] = enum_name(o.reply.rep.status);
    j["reason"] = o.reply.rep.reason;
    j["responder"] = o.reply.rep.responder;
    j["effective_step"] = o.reply.effective_step < 0 ? json::Json() : json::Json(o.reply.effective_step);
  }
  j["verified"] = o.verified;
  j["live"] = o.live_after ? json::Json{{"mode", mode_text(o.live_after->mode)},
                                        {"since_step", o.live_after->since_step < 0
                                                           ? json::Json()
                                                           : json::Json(o.live_after->since_step)}}
                           : json::Json();
  return json::dump(j);
}

std::string loop_key(const std::string& asset_id, const std::string& loop_id) { return asset_id + "/" + loop_id; }

bool selected(const GainsOptions& options, const wire::GainState& state) {
  if (!options.asset_id.empty() && state.asset_id != options.asset_id) return false;
  if (!options.loop_id.empty() && state.loop_id != options.loop_id) return false;
  return true;
}

std::string format_hash(std::uint64_t hash) { return "0x" + text::hex(hash); }

bool history_truncated(const wire::GainState& s) { return !s.history.empty() && s.history.front() > 1; }
// Whether the state names who committed any of its versions (GainState.history_by).
bool committers_known(const wire::GainState& s) {
  return std::any_of(s.history_by.begin(), s.history_by.end(), [](const std::string& b) { return !b.empty(); });
}

void print_gain_states(std::ostream& out, const std::map<std::string, wire::GainState>& states, bool history) {
  for (const auto& [key, s] : states) {
    out << key << " version=" << s.active.version << " hash=" << format_hash(s.active.hash)
        << " class=" << enum_name(s.active.controller_class) << " " << gain_text::gains_text(s.active) << " since_step="
        << (s.active_since_step < 0 ? std::string("unknown") : std::to_string(s.active_since_step))
        << " staged=" << (s.staged_version == 0 ? std::string("none") : std::to_string(s.staged_version));
    if (history) {
      out << " history=" << (history_truncated(s) ? "...," : "");
      for (std::size_t i = 0; i < s.history.size(); ++i) out << (i ? "," : "") << s.history[i];
      // Who committed each version (the identity its request was proven to come from; - unknown).
      if (committers_known(s)) {
        out << " by=" << (history_truncated(s) ? "...," : "");
        for (std::size_t i = 0; i < s.history_by.size(); ++i) {
          out << (i ? "," : "") << (s.history_by[i].empty() ? "-" : s.history_by[i]);
        }
      }
    }
    out << "\n";
  }
}

namespace {

json::Json gain_state_object(const wire::GainState& s, bool history) {
  json::Json gains = json::Json::object();
  for (std::size_t i = 0; i < s.active.values.size() && i < s.active.names.size(); ++i) {
    gains[s.active.names[i]] = s.active.values[i];
  }
  json::Json j{{"asset_id", s.asset_id},
               {"loop_id", s.loop_id},
               {"controller_class", enum_name(s.active.controller_class)},
               {"version", s.active.version},
               {"hash", format_hash(s.active.hash)},
               {"gains", std::move(gains)},
               {"names", s.active.names},
               {"values", s.active.values},
               {"active_since_step", s.active_since_step < 0 ? json::Json() : json::Json(s.active_since_step)},
               {"staged_version", s.staged_version == 0 ? json::Json() : json::Json(s.staged_version)}};
  if (history) {
    j["history"] = s.history;
    if (history_truncated(s)) j["history_truncated"] = true;
    if (committers_known(s)) j["history_by"] = s.history_by;
  }
  return j;
}

}  // namespace

std::string gain_state_json(const wire::GainState& s, bool history) { return json::dump(gain_state_object(s, history)); }

std::string gain_states_json(const std::map<std::string, wire::GainState>& states, bool history) {
  json::Json loops = json::Json::array();
  for (const auto& [key, s] : states) loops.push_back(gain_state_object(s, history));
  return json::dump({{"loops", std::move(loops)}});
}

int rollback_exit_code(const RollbackOutcome& o) {
  if (!o.replied) return kExitTimeout;
  if (o.reply.rep.status != wire::ReplyStatus::STATUS_OK) return kExitRefused;
  return o.verified ? kExitOk : kExitTimeout;
}

void print_rollback(std::ostream& out, const RollbackOutcome& o) {
  const std::string key = loop_key(o.asset_id, o.loop_id);
  if (!o.replied) {
    out << key << ": no reply to the rollback to version " << o.target_version << "\n";
    return;
  }
  if (o.reply.rep.status == wire::ReplyStatus::STATUS_OK) {
    out << key << ": rolled back to version " << o.target_version << " as version " << o.reply.active_version;
    if (o.reply.effective_step >= 0) out << ", effective from step " << o.reply.effective_step;
    else out << " (the loop is not stepping: applied at its next sample)";
    if (o.live_after) out << " (live: " << gain_text::gains_text(o.live_after->active) << ")";
    if (!o.verified) {
      out << "; the live state does not show version " << o.reply.active_version << " yet";
    }
    out << "\n";
    return;
  }
  out << key << ": rollback to version " << o.target_version << " refused (" << enum_name(o.reply.rep.status)
      << "): " << o.reply.rep.reason;
  if (o.live_after) {
    out << "; live version " << (o.verified ? "still " : "now ") << o.live_after->active.version;
  }
  out << "\n";
}

std::string rollback_json(const RollbackOutcome& o) {
  const bool ok = o.replied && o.reply.rep.status == wire::ReplyStatus::STATUS_OK;
  json::Json j{{"ok", ok && o.verified},
               {"asset_id", o.asset_id},
               {"loop_id", o.loop_id},
               {"target_version", o.target_version},
               {"previous_version", o.previous_version},
               {"replied", o.replied}};
  if (o.replied) {
    j["status"] = enum_name(o.reply.rep.status);
    j["reason"] = o.reply.rep.reason;
    j["responder"] = o.reply.rep.responder;
    j["active_version"] = o.reply.active_version;
    j["effective_step"] = o.reply.effective_step < 0 ? json::Json() : json::Json(o.reply.effective_step);
  }
  j["verified"] = o.verified;
  j["live"] = o.live_after ? gain_state_object(*o.live_after, true) : json::Json();
  return json::dump(j);
}

}  // namespace sintonia::ops
