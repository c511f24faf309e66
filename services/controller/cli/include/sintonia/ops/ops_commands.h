#pragma once
// The operator commands over the transport (ops.h holds their pure parsing and formatting).
// Each takes the arguments after the command name, transport flags included (flags.h), writes its
// result to `out` and one-line errors to `err`, and returns the exit code (ops.h: kExit*).
#include <ostream>
#include <string>
#include <vector>

namespace sintonia::ops {

// `sintonia gains`: subscribes to GainState and collects the live state of the selected loops.
// With --asset and --loop it returns as soon as that loop's state arrived; otherwise once no new
// loop or controller has appeared for 300 ms (after the first state), or at --timeout.
int run_gains(std::vector<std::string> args, std::ostream& out, std::ostream& err);

// `sintonia rollback`: reads the loop's live version from GainState (up to --timeout), sends
// GAIN_ROLLBACK {expected_version = that version, target_version = --to} to the gains service and
// waits for the reply (each phase up to --timeout), then reads GainState again: on OK it waits for
// the reply's active version to be live; on refusal it checks that the live version is unchanged.
// An unknown loop is still sent (expected_version 0) so that the controller's reply says why.
int run_rollback(std::vector<std::string> args, std::ostream& out, std::ostream& err);

// `sintonia mode ASSET [MODE]`: reads the asset's ModeState (up to --timeout); with MODE, sends a
// ModeRequest to the mode service (resent each second until a reply: a mode request is
// idempotent), waits for the reply, then reads ModeState again: on OK until it
// shows the requested mode; on refusal it checks that the live mode is unchanged.
int run_mode(std::vector<std::string> args, std::ostream& out, std::ostream& err);

}  // namespace sintonia::ops
