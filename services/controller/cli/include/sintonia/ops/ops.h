#pragma once
// Operator commands over the running system: `sintonia gains` (the live gain state of every loop),
// `sintonia rollback` (return a loop to a committed version) and `sintonia mode` (a quadcopter's
// flight mode). This header is the pure part:
// argument parsing and output formatting over sintonia::wire structs (std only, no DDS, no clocks);
// ops_commands.h runs them over the transport.
#include <cstdint>
#include <map>
#include <optional>
#include <ostream>
#include <stdexcept>
#include <string>
#include <vector>

#include "sintonia/cli_args/cli_args.h"
#include "sintonia/wire/types.h"

namespace sintonia::ops {

// Exit codes of the commands.
inline constexpr int kExitOk = 0;
inline constexpr int kExitRefused = 1;    // refused by the controller, or the asset/loop is unknown
inline constexpr int kExitUsage = 2;      // bad flags, or the transport could not start
inline constexpr int kExitTimeout = 3;    // no gain state, service or reply within --timeout

// Thrown by the parsers; the message names the flag and what it accepts.
class UsageError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

struct GainsOptions {
  std::string asset_id;   // empty: every asset
  std::string loop_id;    // empty: every loop (requires asset_id when set)
  bool history = false;
  bool json = false;
  double timeout_s = 5.0;  // > 0
  std::optional<std::string> help;  // --help, --version or --complete-words: the text to print
};

struct RollbackOptions {
  std::string asset_id;    // required
  std::string loop_id;     // required
  std::uint64_t to_version = 0;  // required, >= 1
  std::optional<std::uint64_t> expected_version;  // --expected: sent instead of the live version
  bool json = false;
  double timeout_s = 5.0;  // > 0
  std::optional<std::string> help;  // --help, --version or --complete-words: the text to print
};

struct ModeOptions {
  std::string asset_id;                   // required (first positional argument)
  std::optional<wire::FlightMode> mode;   // second positional argument; none: print the live mode
  bool json = false;
  double timeout_s = 5.0;  // > 0
  std::optional<std::string> help;  // --help, --version or --complete-words: the text to print
};

using cli_args::MoreFlags;

// Parse the command's flags (and `more`); --help's text is generated from them.
// Throws UsageError naming the flag, e.g. "--to must be an integer >= 1 (got 'x')".
GainsOptions parse_gains_args(const std::vector<std::string>& args, const MoreFlags& more = {});
RollbackOptions parse_rollback_args(const std::vector<std::string>& args, const MoreFlags& more = {});
// `MODE` is rate, stabilized or position, e.g. "MODE must be rate, stabilized or position (got 'acro')".
ModeOptions parse_mode_args(const std::vector<std::string>& args, const MoreFlags& more = {});

// "<asset>/<loop>", the key the commands use for a loop.
std::string loop_key(const std::string& asset_id, const std::string& loop_id);

// True when `state` is selected by the options' asset/loop filter.
bool selected(const GainsOptions& options, const wire::GainState& state);

// The hash as 16 lower-case hex digits with a 0x prefix (a 64-bit integer does not fit a JSON number).
std::string format_hash(std::uint64_t hash);

// True when the published history starts after version 1: the controller publishes the last 64
// committed versions only (its durable store keeps them all).
bool history_truncated(const wire::GainState& state);

// One line per loop, sorted by key:
//   quad-a/rate version=3 hash=0x... class=CTRL_PI kp=0.5 ki=0.1 since_step=1234 staged=none
// since_step is "unknown" when the controller reports −1 (not applied yet, or before its restart);
// staged is "none" for 0. With `history`, " history=1,2,3" is appended (" history=...,37,...,100"
// when truncated).
void print_gain_states(std::ostream& out, const std::map<std::string, wire::GainState>& states, bool history);

// One JSON document: {"loops":[{...}, ...]} with asset_id, loop_id, controller_class, version,
// hash (string), gains (object name -> value), names, values, active_since_step (null when −1),
// staged_version (null when 0) and, with `history`, history (array of versions) and, when it is
// truncated, "history_truncated":true.
std::string gain_states_json(const std::map<std::string, wire::GainState>& states, bool history);
// The object of one loop, as inside gain_states_json.
std::string gain_state_json(const wire::GainState& state, bool history);

// The rollback's outcome, for printing.
struct RollbackOutcome {
  std::string asset_id, loop_id;
  std::uint64_t target_version = 0;
  std::uint64_t previous_version = 0;   // the live version the request named as expected_version
  bool replied = false;
  wire::GainReply reply;
  std::optional<wire::GainState> live_after;  // the GainState read after the reply
  bool verified = false;  // live_after agrees with the reply (changed on OK, unchanged on refusal)
};

// The command's exit code for an outcome: 0 when OK and verified, 1 when refused, 3 when there was
// no reply or the live state never confirmed an OK.
int rollback_exit_code(const RollbackOutcome& outcome);

// Text: on success "quad-a/rate: rolled back to version 1 as version 4, effective from step 1234
// (live: kp=0.5 ki=0.1)"; on refusal "quad-a/rate: rollback to version 9 refused (STATUS_NOT_FOUND):
// <reason>; live version still 3".
void print_rollback(std::ostream& out, const RollbackOutcome& outcome);
std::string rollback_json(const RollbackOutcome& outcome);

// "rate", "stabilized", "position" (the CLI's and the fleet file's spelling), or "UNKNOWN(<n>)".
std::string mode_text(wire::FlightMode mode);

// `sintonia mode`'s outcome: a query (no mode asked) reads ModeState only.
struct ModeOutcome {
  std::string asset_id;
  std::optional<wire::FlightMode> requested;
  bool replied = false;
  wire::ModeReply reply;
  std::optional<wire::ModeState> live_after;  // the ModeState read last
  bool verified = false;  // live_after agrees (the requested mode on OK, the earlier mode on refusal)
};

// 0 when the query found the state, or the switch is OK and verified; 1 refused (or a query found
// no mode state: unknown asset or not a quadcopter); 3 no reply, or an OK never confirmed.
int mode_exit_code(const ModeOutcome& outcome);

// Text: "quad-1: mode stabilized, effective from step 1234"; a query "quad-1: mode position since
// step 0"; a refusal "quad-1: mode rate refused (STATUS_REJECTED): <reason>; live mode still position".
void print_mode(std::ostream& out, const ModeOutcome& outcome);
std::string mode_json(const ModeOutcome& outcome);

// The name of an enumerator, e.g. "STATUS_NOT_FOUND", or "UNKNOWN(<n>)".
template <class E>
std::string enum_name(E value) {
  const auto i = static_cast<std::size_t>(value);
  const auto& names = wire::EnumInfo<E>::kNames;
  if (i < names.size()) return std::string(names[i]);
  return "UNKNOWN(" + std::to_string(static_cast<long long>(value)) + ")";
}

}  // namespace sintonia::ops
