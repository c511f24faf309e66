// What an attacker or a curious participant tries on a secured system, run as its own process
// (Cyclone takes one identity per process and domain). Prints "PROBE key=value" lines for the test
// (Fast DDS logs to stdout too).
//   security_probe rogue    <transport flags>   every request of the outside probe report, a forged
//                                                GainState (v999), and what it could read
//   security_probe observer <transport flags>   reads gains and samples, tries to request
//   security_probe rollback <transport flags> --to V --expected E
//                                                a stage, then a rollback, of quad-t/rate whose
//                                                requester field says "tuner", whoever sends them
#include <unistd.h>

#include <atomic>
#include <iostream>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "sintonia/transport/flags.h"
#include "sintonia/transport/request_reply.h"
#include "sintonia/transport/topics.h"

namespace st = sintonia::transport;
namespace wire = sintonia::wire;
using namespace std::chrono_literals;

namespace {

const std::string kAsset = "quad-t";
const std::string kLoop = "rate";

// The reply to `request` within `wait` (resent each second meanwhile), or "none".
template <class Req, class Rep>
std::string outcome(st::Requester<Req, Rep>& r, Req request, std::chrono::milliseconds wait = 2s) {
  static int n = 0;
  request.req.request_id = "probe-" + std::to_string(getpid()) + "-" + std::to_string(n++);
  request.req.requester = "tuner";
  const auto reply = r.call(request, wait);
  if (!reply) return "none";
  const auto status = static_cast<std::size_t>(reply->rep.status);
  return std::string(wire::EnumInfo<wire::ReplyStatus>::kNames.at(status)) + " " + reply->rep.reason;
}

// What it reads: GainStates not its own forgeries, and sample batches. A subscription its own
// permissions refuse reads nothing.
struct Reads {
  std::atomic<int> gain_states{0}, batches{0};
  std::optional<st::Subscription<wire::GainState>> states;
  std::optional<st::Subscription<wire::SampleBatch>> samples;
  explicit Reads(st::Transport& t) {
    try {
      states.emplace(t, st::topics::gain_state(), [this](const wire::GainState& g) {
        if (g.active.version != 999) ++gain_states;
      });
    } catch (const st::TransportError&) {
    }
    try {
      samples.emplace(t, st::topics::loop_samples(), [this](const wire::SampleBatch&) { ++batches; });
    } catch (const st::TransportError&) {
    }
  }
};

// Sends `request` on `service` (its requester field saying "tuner"): the reply, "none" when nobody
// answers, or "refused ..." when this identity's own access control refuses the endpoint.
template <class Req, class Rep>
std::string request(st::Transport& t, const char* service, Req r) {
  try {
    st::Requester<Req, Rep> requester(t, service);
    return outcome(requester, std::move(r));
  } catch (const st::TransportError& e) {
    return std::string("refused ") + e.what();
  }
}

template <class Req, class Rep>
void print_request(st::Transport& t, const char* key, const char* service, Req r) {
  const std::string got = request<Req, Rep>(t, service, std::move(r));  // before the line: Fast logs to stdout
  std::cout << "PROBE " << key << "=" << got << std::endl;
}

int rogue(st::Transport& t) {
  Reads reads(t);
  bool matched = false;
  try {
    st::Requester<wire::GainRequest, wire::GainReply> gains(t, st::topics::kServiceGains);
    matched = gains.wait_for_service(3s);
  } catch (const st::TransportError&) {
  }
  std::cout << "PROBE gains_service=" << (matched ? "matched" : "none") << std::endl;
  wire::GainRequest stage;
  stage.asset_id = stage.gains.asset_id = kAsset;
  stage.loop_id = stage.gains.loop_id = kLoop;
  stage.action = wire::GainAction::GAIN_STAGE;
  stage.gains.values = {19.5};
  stage.expected_version = 1;
  print_request<wire::GainRequest, wire::GainReply>(t, "stage", st::topics::kServiceGains, stage);
  wire::GainRequest commit = stage;
  commit.action = wire::GainAction::GAIN_COMMIT;
  print_request<wire::GainRequest, wire::GainReply>(t, "commit", st::topics::kServiceGains, commit);
  wire::ExperimentCommand start;
  start.asset_id = kAsset;
  start.loop_id = kLoop;
  start.action = wire::ExperimentAction::EXPERIMENT_START;
  start.experiment_id = "open-loop-square";
  print_request<wire::ExperimentCommand, wire::ExperimentAck>(t, "experiment", st::topics::kServiceExperiments, start);
  wire::ModeRequest mode;
  mode.asset_id = kAsset;
  mode.mode = wire::FlightMode::MODE_RATE;
  print_request<wire::ModeRequest, wire::ModeReply>(t, "mode", st::topics::kServiceMode, mode);
  wire::TuningRequest job;
  job.job_id = "rogue-job";
  job.asset_id = kAsset;
  job.loop_ids = {kLoop};
  print_request<wire::TuningRequest, wire::TuningReply>(t, "job", st::topics::kServiceTuning, job);
  wire::GainState forged;
  forged.asset_id = forged.active.asset_id = kAsset;
  forged.loop_id = forged.active.loop_id = kLoop;
  forged.active.version = 999;
  forged.active.values = {19.5};
  std::string forging = "written";
  try {
    st::Writer<wire::GainState> forged_state(t, st::topics::gain_state());
    for (int i = 0; i < 5; ++i) forged_state.write(forged);
    std::this_thread::sleep_for(1s);
  } catch (const st::TransportError& e) {
    forging = std::string("refused ") + e.what();
  }
  std::cout << "PROBE forged_state=" << forging << std::endl;
  std::cout << "PROBE gain_states_read=" << reads.gain_states << std::endl << "PROBE batches_read=" << reads.batches << std::endl;
  return 0;
}

// Each endpoint an observer may not have: "refused" with the transport's reason, or "created".
template <class Make>
std::string attempt(Make make) {
  try {
    make();
    return "created";
  } catch (const st::TransportError& e) {
    return std::string("refused ") + e.what();
  }
}

int observer(st::Transport& t) {
  Reads reads(t);
  st::wait_until([&] { return reads.gain_states > 0 && reads.batches > 0; }, 20s);
  std::cout << "PROBE gain_states_read=" << reads.gain_states << std::endl << "PROBE batches_read=" << reads.batches << std::endl;
  // Each attempt is made before its line is printed: Fast DDS logs the refusal to stdout.
  const std::string gains = attempt([&] { st::Requester<wire::GainRequest, wire::GainReply> r(t, st::topics::kServiceGains); });
  const std::string tuning =
      attempt([&] { st::Requester<wire::TuningRequest, wire::TuningReply> r(t, st::topics::kServiceTuning); });
  const std::string state = attempt([&] { st::Writer<wire::GainState> w(t, st::topics::gain_state()); });
  std::cout << "PROBE gains_requester=" << gains << std::endl;
  std::cout << "PROBE tuning_requester=" << tuning << std::endl;
  std::cout << "PROBE gain_state_writer=" << state << std::endl;
  return 0;
}

int rollback(st::Transport& t, std::uint64_t to, std::uint64_t expected) {
  st::Requester<wire::GainRequest, wire::GainReply> gains(t, st::topics::kServiceGains);
  if (!gains.wait_for_service(30s)) {
    std::cout << "PROBE rollback=none" << std::endl;
    return 0;
  }
  // First a stage of its own choosing, which only a tuner may do.
  wire::GainRequest stage;
  stage.asset_id = stage.gains.asset_id = kAsset;
  stage.loop_id = stage.gains.loop_id = kLoop;
  stage.action = wire::GainAction::GAIN_STAGE;
  stage.gains.values = {0.5};
  stage.expected_version = expected;
  const std::string staged = outcome(gains, stage, 30s);  // secured matching is slow on a loaded host
  std::cout << "PROBE stage=" << staged << std::endl;
  wire::GainRequest r;
  r.asset_id = kAsset;
  r.loop_id = kLoop;
  r.action = wire::GainAction::GAIN_ROLLBACK;
  r.target_version = to;
  r.expected_version = expected;
  const std::string rollback_outcome = outcome(gains, r, 30s);
  std::cout << "PROBE rollback=" << rollback_outcome << std::endl;
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  try {
    st::Config config = st::parse_transport_flags(args);
    auto t = st::make_transport(config);
    if (args.size() == 1 && args[0] == "rogue") return rogue(*t);
    if (args.size() == 1 && args[0] == "observer") return observer(*t);
    if (args.size() == 5 && args[0] == "rollback" && args[1] == "--to" && args[3] == "--expected")
      return rollback(*t, std::stoull(args[2]), std::stoull(args[4]));
    std::cerr << "usage: security_probe rogue|observer|rollback --to V --expected E [transport flags]\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "security_probe: " << e.what() << "\n";
    return 1;
  }
}
