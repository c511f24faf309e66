// sintonia-tuner: the tuner daemon (tuning jobs over DDS; see tuner_node.h).
//   sintonia-tuner --config FILE [--state-dir DIR] [--report-dir DIR] [--service-id ID]
//                  [--wait-gains-s S] <transport flags>
// Exit codes: 0 stopped by SIGINT/SIGTERM; 2 bad flags or configuration (one line on stderr naming
// the flag, or the file, line and key); 1 transport or journal failure.
#include <chrono>
#include <iostream>
#include <optional>
#include <thread>

#include "sintonia/daemon/daemon.h"
#include "sintonia/log/log.h"
#include "sintonia/transport/flags.h"
#include "sintonia/tuner/tuner_node.h"

namespace {

constexpr const char* kUsage =
    "usage: sintonia-tuner --config FILE [options] [transport flags]\n"
    "  --config FILE          fleet file; its [asset]/[loop] sections are the loops the tuner may tune\n"
    "  --state-dir DIR        job journal (DIR/journal.bin, fsync per record); interrupted jobs are\n"
    "                         recovered at start (rolled back, reported PHASE_FAILED). Without it: no journal\n"
    "  --report-dir DIR       job reports, DIR/<job_id>/ (default reports)\n"
    "  --service-id ID        heartbeat, reply and requester identity (default tuner)\n"
    "  --wait-gains-s S       wait up to S s for every loop's GainState before READY (default 10)\n";

}  // namespace

int main(int argc, char** argv) {
  namespace st = sintonia::transport;
  namespace tu = sintonia::tuner;
  namespace sd = sintonia::daemon;
  std::vector<std::string> args(argv + 1, argv + argc);
  st::Config tconfig;
  tu::TunerNodeConfig config;
  std::string config_path;
  double wait_gains_s = 10.0;
  try {
    tconfig = st::parse_transport_flags(args);
    const auto flags =
        sd::parse_flags(args, {"--config", "--state-dir", "--report-dir", "--service-id", "--wait-gains-s"});
    if (!flags) {
      std::cout << kUsage << st::kTransportFlagsHelp;
      return 0;
    }
    for (const auto& [a, v] : *flags) {
      if (a == "--config") config_path = v;
      else if (a == "--state-dir") config.state_dir = v;
      else if (a == "--report-dir") config.report_dir = v;
      else if (a == "--service-id") config.service_id = v;
      else wait_gains_s = sd::parse_number(a, v);
    }
    if (wait_gains_s < 0) throw std::invalid_argument("--wait-gains-s must be >= 0");
    if (config_path.empty()) throw std::invalid_argument("--config FILE is required");
    if (config.report_dir.empty()) throw std::invalid_argument("--report-dir must not be empty");
    if (config.service_id.empty()) throw std::invalid_argument("--service-id must not be empty");
    config.loops = tu::loops_from_fleet_file(config_path);
    if (config.loops.empty()) throw std::invalid_argument(config_path + ": no [loop] sections: nothing to tune");
  } catch (const std::exception& e) {
    sintonia::log::error(std::string("sintonia-tuner: ") + e.what());
    return 2;
  }
  sd::install_stop_signals();
  try {
    tconfig.participant_name = config.service_id;
    config.vendor = std::string(st::to_string(tconfig.backend));
    auto transport = st::make_transport(tconfig);
    const std::size_t loops = config.loops.size();
    std::optional<tu::TunerNode> node;
    node.emplace(*transport, std::move(config));
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(static_cast<long>(wait_gains_s * 1000));
    while (!sd::stop_requested() && node->counters().gain_states_seen < loops && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    const tu::TunerCounters c0 = node->counters();
    std::cout << "READY tuner loops=" << loops << " gain_states=" << c0.gain_states_seen
              << " recovered=" << c0.jobs_recovered << std::endl;
    while (!sd::stop_requested()) std::this_thread::sleep_for(std::chrono::milliseconds(20));
    node->stop();
    const tu::TunerCounters c = node->counters();
    std::cout << "STOPPED tuner requests=" << c.requests << " accepted=" << c.accepted << " controls=" << c.controls
              << " calls_failed=" << c.calls_failed << std::endl;
  } catch (const st::TransportError& e) {
    sintonia::log::error(std::string("sintonia-tuner: ") + e.what());
    return 1;
  } catch (const std::invalid_argument& e) {
    sintonia::log::error(std::string("sintonia-tuner: ") + e.what());
    return 2;
  } catch (const std::exception& e) {
    sintonia::log::error(std::string("sintonia-tuner: ") + e.what());
    return 1;
  }
  return 0;
}
