// What an attacker or a curious participant tries on a secured system, run as its own process
// (Cyclone takes one identity per process and domain). Prints "PROBE key=value" lines for the test
// (Fast DDS logs to stdout too).
//   security_probe rogue    <transport flags>   every request of the outside probe report, a forged
//                                                GainState (v999), and what it could read
//   security_probe observer <transport flags>   reads gains and samples, tries to request
//   security_probe rollback <transport flags> --to V --expected E
//                                                a rollback of quad-t/rate whose requester field says
//                                                "tuner", whoever sends it
#include <unistd.h>

#include <atomic>
#include <iostream>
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

template <class Req, class Rep>
std::string outcome(st::Requester<Req, Rep>& r, Req request) {
  static int n = 0;
  request.req.request_id = "probe-" + std::to_string(getpid()) + "-" + std::to_string(n++);
  request.req.requester = "tuner";
  const auto reply = r.call(request, 2s);
  if (!reply) return "none";
  const auto status = static_cast<std::size_t>(reply->rep.status);
  return std::string(wire::EnumInfo<wire::ReplyStatus>::kNames.at(status)) + " " + reply->rep.reason;
}

// What it reads in `seconds`: GainStates not its own forgeries, and sample batches.
struct Reads {
  std::atomic<int> gain_states{0}, batches{0};
  st::Subscription<wire::GainState> states;
  st::Subscription<wire::SampleBatch> samples;
  explicit Reads(st::Transport& t)
      : states(t, st::topics::gain_state(),
               [this](const wire::GainState& g) {
                 if (g.active.version != 999) ++gain_states;
               }),
        samples(t, st::topics::loop_samples(), [this](const wire::SampleBatch&) { ++batches; }) {}
};

int rogue(st::Transport& t) {
  Reads reads(t);
  st::Requester<wire::GainRequest, wire::GainReply> gains(t, st::topics::kServiceGains);
  st::Requester<wire::ExperimentCommand, wire::ExperimentAck> experiments(t, st::topics::kServiceExperiments);
  st::Requester<wire::ModeRequest, wire::ModeReply> modes(t, st::topics::kServiceMode);
  st::Requester<wire::TuningRequest, wire::TuningReply> tuning(t, st::topics::kServiceTuning);
  st::Writer<wire::GainState> forged_state(t, st::topics::gain_state());
  const bool matched = gains.wait_for_service(3s);
  std::cout << "PROBE gains_service=" << (matched ? "matched" : "none") << std::endl;
  wire::GainRequest stage;
  stage.asset_id = stage.gains.asset_id = kAsset;
  stage.loop_id = stage.gains.loop_id = kLoop;
  stage.action = wire::GainAction::GAIN_STAGE;
  stage.gains.values = {19.5};
  stage.expected_version = 1;
  const std::string stage_outcome = outcome(gains, stage);
  std::cout << "PROBE stage=" << stage_outcome << std::endl;
  wire::GainRequest commit = stage;
  commit.action = wire::GainAction::GAIN_COMMIT;
  const std::string commit_outcome = outcome(gains, commit);
  std::cout << "PROBE commit=" << commit_outcome << std::endl;
  wire::ExperimentCommand start;
  start.asset_id = kAsset;
  start.loop_id = kLoop;
  start.action = wire::ExperimentAction::EXPERIMENT_START;
  start.experiment_id = "open-loop-square";
  const std::string experiment_outcome = outcome(experiments, start);
  std::cout << "PROBE experiment=" << experiment_outcome << std::endl;
  wire::ModeRequest mode;
  mode.asset_id = kAsset;
  mode.mode = wire::FlightMode::MODE_RATE;
  const std::string mode_outcome = outcome(modes, mode);
  std::cout << "PROBE mode=" << mode_outcome << std::endl;
  wire::TuningRequest job;
  job.job_id = "rogue-job";
  job.asset_id = kAsset;
  job.loop_ids = {kLoop};
  const std::string job_outcome = outcome(tuning, job);
  std::cout << "PROBE job=" << job_outcome << std::endl;
  wire::GainState forged;
  forged.asset_id = forged.active.asset_id = kAsset;
  forged.loop_id = forged.active.loop_id = kLoop;
  forged.active.version = 999;
  forged.active.values = {19.5};
  for (int i = 0; i < 5; ++i) forged_state.write(forged);
  std::this_thread::sleep_for(1s);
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
  wire::GainRequest r;
  r.asset_id = kAsset;
  r.loop_id = kLoop;
  r.action = wire::GainAction::GAIN_ROLLBACK;
  r.target_version = to;
  r.expected_version = expected;
  const std::string rollback_outcome = outcome(gains, r);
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
