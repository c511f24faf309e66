#include "sintonia/ops/ops_commands.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <map>
#include <mutex>
#include <optional>
#include <thread>

#include "sintonia/transport/flags.h"
#include "sintonia/transport/request_reply.h"
#include "sintonia/ops/ops.h"
#include "sintonia/text/wall_clock.h"
#include "sintonia/transport/topics.h"

namespace sintonia::ops {
namespace {

namespace st = sintonia::transport;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;
using text::wall_ns;

std::chrono::milliseconds to_ms(double s) { return std::chrono::milliseconds(static_cast<long long>(s * 1000.0)); }

std::string where(const st::Config& c) {
  return "vendor " + std::string(st::to_string(c.backend)) + ", domain " + std::to_string(c.domain_id) +
         ", partition '" + c.partition + "'";
}

// The latest GainState per loop key among those `keep` accepts, with the time a new key or a new
// writer was last seen (the settle rule of `gains`).
class StateCollector {
 public:
  template <class Keep>
  StateCollector(st::Transport& t, Keep keep)
      : sub_(t, st::topics::gain_state(), [this, keep](const wire::GainState& g) {
          if (!keep(g)) return;
          std::lock_guard lock(mutex_);
          const std::string key = loop_key(g.asset_id, g.loop_id);
          if (!states_.count(key)) last_change_ = Clock::now();
          states_[key] = g;
          ++received_;
        }) {}
  std::map<std::string, wire::GainState> states() {
    std::lock_guard lock(mutex_);
    return states_;
  }
  std::optional<wire::GainState> get(const std::string& key) {
    std::lock_guard lock(mutex_);
    auto it = states_.find(key);
    if (it == states_.end()) return std::nullopt;
    return it->second;
  }
  bool empty() {
    std::lock_guard lock(mutex_);
    return states_.empty();
  }
  // Time since the last new key or the last change in matched controllers.
  Clock::duration quiet_for() {
    const int writers = sub_.matched_writers();
    std::lock_guard lock(mutex_);
    if (writers != writers_) {
      writers_ = writers;
      last_change_ = Clock::now();
    }
    return Clock::now() - last_change_;
  }

 private:
  std::mutex mutex_;
  std::map<std::string, wire::GainState> states_;
  std::size_t received_ = 0;
  int writers_ = 0;
  Clock::time_point last_change_ = Clock::now();
  st::Subscription<wire::GainState> sub_;  // last: destroyed first, before the state it fills
};

// A request id no other process and no other request of this one uses: command, host, pid, time.
std::string unique_request_id(const std::string& command) {
  char host[256] = "host";
  gethostname(host, sizeof host - 1);
  return command + "-" + std::string(host) + "-" + std::to_string(getpid()) + "-" + std::to_string(wall_ns());
}

// The transport flags and the command's own (`parse` turns the rest into Options). Returns the exit
// code to stop with (a usage error, or --help printed), or nullopt to go on.
template <class Options, class Parse>
std::optional<int> parse_command(const std::vector<std::string>& args, const std::string& name, Parse parse,
                                 st::Config& tc, Options& o, std::ostream& out, std::ostream& err) {
  try {
    o = parse(args, [&tc](CLI::App& app) { st::add_transport_flags(app, tc); });
  } catch (const std::exception& e) {
    err << "sintonia " << name << ": " << e.what() << "\n";
    return kExitUsage;
  }
  if (o.help) {
    out << *o.help;
    return kExitOk;
  }
  tc.participant_name = "sintonia-" + name;
  return std::nullopt;
}

// Whether the live state agrees with a reply: an accepted request must show in it (`applied`)
// within `timeout`; a refused one must leave it as it was (`unchanged`), checked after 200 ms for a
// state already on its way.
template <class Applied, class Unchanged>
bool state_agrees(bool accepted, Applied applied, Unchanged unchanged, std::chrono::milliseconds timeout) {
  if (accepted) return st::wait_until(applied, timeout);
  std::this_thread::sleep_for(200ms);
  return unchanged();
}

}  // namespace

int run_gains(std::vector<std::string> args, std::ostream& out, std::ostream& err) {
  st::Config tc;
  GainsOptions o;
  if (const auto stop = parse_command(args, "gains", parse_gains_args, tc, o, out, err)) return *stop;
  std::map<std::string, wire::GainState> states;
  try {
    auto transport = st::make_transport(tc);
    StateCollector collector(*transport, [&o](const wire::GainState& g) { return selected(o, g); });
    const bool one_loop = !o.loop_id.empty();
    st::wait_until(
        [&] {
          if (collector.empty()) return false;
          return one_loop || collector.quiet_for() >= 300ms;
        },
        to_ms(o.timeout_s));
    states = collector.states();
  } catch (const st::TransportError& e) {
    err << "sintonia gains: " << e.what() << "\n";
    return kExitUsage;
  }
  if (states.empty()) {
    if (o.asset_id.empty()) {
      err << "sintonia gains: no gain state received within " << o.timeout_s << " s (" << where(tc)
          << "): is sintonia-controller running there?\n";
      return kExitTimeout;
    }
    err << "sintonia gains: unknown "
        << (o.loop_id.empty() ? "asset '" + o.asset_id + "'" : "loop '" + loop_key(o.asset_id, o.loop_id) + "'")
        << ": no gain state received for it within "
        << o.timeout_s << " s (" << where(tc) << ")\n";
    return kExitRefused;
  }
  if (o.json) out << gain_states_json(states, o.history) << "\n";
  else print_gain_states(out, states, o.history);
  return kExitOk;
}

int run_rollback(std::vector<std::string> args, std::ostream& out, std::ostream& err) {
  st::Config tc;
  RollbackOptions o;
  if (const auto stop = parse_command(args, "rollback", parse_rollback_args, tc, o, out, err)) return *stop;
  const std::string key = loop_key(o.asset_id, o.loop_id);
  const auto timeout = to_ms(o.timeout_s);
  RollbackOutcome outcome;
  outcome.asset_id = o.asset_id;
  outcome.loop_id = o.loop_id;
  outcome.target_version = o.to_version;
  try {
    auto transport = st::make_transport(tc);
    StateCollector collector(*transport, [&o](const wire::GainState& g) {
      return g.asset_id == o.asset_id && g.loop_id == o.loop_id;
    });
    st::Requester<wire::GainRequest, wire::GainReply> gains(*transport, st::topics::kServiceGains);
    st::wait_until([&] { return collector.get(key).has_value(); }, timeout);
    const std::optional<wire::GainState> before = collector.get(key);
    if (!gains.wait_for_service(timeout)) {
      err << "sintonia rollback: no gains service (sintonia-controller) within " << o.timeout_s << " s ("
          << where(tc) << ")\n";
      return kExitTimeout;
    }
    outcome.previous_version = before ? before->active.version : 0;
    wire::GainRequest req;
    req.req.request_id = unique_request_id("rollback");
    req.req.sent_ns = wall_ns();
    req.asset_id = o.asset_id;
    req.loop_id = o.loop_id;
    req.action = wire::GainAction::GAIN_ROLLBACK;
    req.gains.asset_id = o.asset_id;
    req.gains.loop_id = o.loop_id;
    req.expected_version = o.expected_version.value_or(outcome.previous_version);
    req.target_version = o.to_version;
    const auto reply = gains.call(req, timeout);
    if (reply) {
      outcome.replied = true;
      outcome.reply = *reply;
      outcome.verified = state_agrees(
          reply->rep.status == wire::ReplyStatus::STATUS_OK,
          [&] {
            const auto now = collector.get(key);
            return now && now->active.version == reply->active_version;
          },
          [&] {
            const auto now = collector.get(key);
            return !before || (now && now->active.version == before->active.version);
          },
          timeout);
      outcome.live_after = collector.get(key);
    }
  } catch (const st::TransportError& e) {
    err << "sintonia rollback: " << e.what() << "\n";
    return kExitUsage;
  }
  const int code = rollback_exit_code(outcome);
  if (o.json) out << rollback_json(outcome) << "\n";
  if (code == kExitOk) {
    if (!o.json) print_rollback(out, outcome);
  } else {
    err << "sintonia rollback: ";
    print_rollback(err, outcome);
    if (!outcome.replied) err << "  (no reply within " << o.timeout_s << " s; " << where(tc) << ")\n";
  }
  return code;
}

int run_mode(std::vector<std::string> args, std::ostream& out, std::ostream& err) {
  st::Config tc;
  ModeOptions o;
  if (const auto stop = parse_command(args, "mode", parse_mode_args, tc, o, out, err)) return *stop;
  const auto timeout = to_ms(o.timeout_s);
  ModeOutcome outcome;
  outcome.asset_id = o.asset_id;
  outcome.requested = o.mode;
  try {
    auto transport = st::make_transport(tc);
    std::mutex mutex;
    std::optional<wire::ModeState> live;
    st::Subscription<wire::ModeState> states(*transport, st::topics::mode_state(), [&](const wire::ModeState& m) {
      if (m.asset_id != o.asset_id) return;
      std::lock_guard lock(mutex);
      live = m;
    });
    const auto current = [&] {
      std::lock_guard lock(mutex);
      return live;
    };
    st::wait_until([&] { return current().has_value(); }, timeout);
    const std::optional<wire::ModeState> before = current();
    if (o.mode) {
      st::Requester<wire::ModeRequest, wire::ModeReply> modes(*transport, st::topics::kServiceMode);
      if (!modes.wait_for_service(timeout)) {
        err << "sintonia mode: no mode service (sintonia-controller) within " << o.timeout_s << " s (" << where(tc)
            << ")\n";
        return kExitTimeout;
      }
      wire::ModeRequest req;
      req.req.request_id = unique_request_id("mode");
        req.req.sent_ns = wall_ns();
      req.asset_id = o.asset_id;
      req.mode = *o.mode;
      const std::optional<wire::ModeReply> reply = modes.call(req, timeout);  // resent each second until answered
      if (reply) {
        outcome.replied = true;
        outcome.reply = *reply;
        outcome.verified = state_agrees(
            reply->rep.status == wire::ReplyStatus::STATUS_OK,
            [&] {
              const auto now = current();
              return now && now->mode == *o.mode && (reply->effective_step < 0 || now->since_step == reply->effective_step);
            },
            [&] {
              const auto now = current();
              return !before || (now && now->mode == before->mode && now->since_step == before->since_step);
            },
            timeout);
      }
    }
    outcome.live_after = current();
  } catch (const st::TransportError& e) {
    err << "sintonia mode: " << e.what() << "\n";
    return kExitUsage;
  }
  const int code = mode_exit_code(outcome);
  if (o.json) out << mode_json(outcome) << "\n";
  if (code == kExitOk) {
    if (!o.json) print_mode(out, outcome);
  } else {
    err << "sintonia mode: ";
    print_mode(err, outcome);
    if (o.mode && !outcome.replied) err << "  (no reply within " << o.timeout_s << " s; " << where(tc) << ")\n";
  }
  return code;
}

}  // namespace sintonia::ops
