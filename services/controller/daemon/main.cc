// sintonia-controller: the controller daemon. Hosts every [asset]/[loop] of a fleet file.
//   sintonia-controller --config FILE [--state-dir DIR] [--clock lockstep|realtime]
//                       [--service-id ID] [--cpu-latency-us US] <transport flags>
// The loops are stepped by the plant's samples in both clocks (the plant owns time); --clock is
// accepted so both daemons of a fleet take the same flags.
// Exit codes: 0 stopped by SIGINT/SIGTERM; 2 bad flags, configuration or gain store (one line on
// stderr naming the flag, or the file, line and key); 1 transport failure.
#include <chrono>
#include <iostream>
#include <optional>
#include <thread>

#include "sintonia/daemon/daemon.h"
#include "sintonia/log/log.h"
#include "sintonia/transport/flags.h"
#include "sintonia/controller/controller_node.h"

namespace {

constexpr const char* kUsage =
    "usage: sintonia-controller --config FILE [options] [transport flags]\n"
    "  --config FILE          fleet file; its [asset]/[loop] sections are hosted\n"
    "  --state-dir DIR        durable gain store (committed history per loop); without it\n"
    "                         commits live in memory only\n"
    "  --clock lockstep|realtime  accepted for symmetry with plantsim (the plant owns time)\n"
    "  --service-id ID        heartbeat and reply identity (default controller)\n";

}  // namespace

int main(int argc, char** argv) {
  namespace st = sintonia::transport;
  namespace sc = sintonia::controller;
  namespace sd = sintonia::daemon;
  std::vector<std::string> args(argv + 1, argv + argc);
  st::Config tconfig;
  std::string config_path, state_dir, service_id = "controller", clock = "lockstep";
  std::vector<sc::AssetConfig> assets;
  std::optional<sc::GainStore> store;
  std::optional<sd::CpuLatencyRequest> cpu_latency;
  try {
    tconfig = st::parse_transport_flags(args);
    const auto flags =
        sd::parse_flags(args, {"--config", "--state-dir", "--service-id", "--clock", "--cpu-latency-us"});
    if (!flags) {
      std::cout << kUsage << sd::kCpuLatencyFlagHelp << st::kTransportFlagsHelp;
      return 0;
    }
    for (const auto& [a, v] : *flags) {
      if (a == "--config") config_path = v;
      else if (a == "--state-dir") state_dir = v;
      else if (a == "--service-id") service_id = v;
      else if (a == "--cpu-latency-us") cpu_latency.emplace(sd::parse_cpu_latency_us(v));
      else clock = v;
    }
    if (clock != "lockstep" && clock != "realtime") {
      throw std::invalid_argument("--clock must be lockstep or realtime (got \"" + clock + "\")");
    }
    if (config_path.empty()) throw std::invalid_argument("--config FILE is required");
    assets = sc::controller_assets_from(sintonia::fleet::read_fleet_file(config_path));
    if (!state_dir.empty()) store.emplace(state_dir);
  } catch (const sc::StoreError& e) {
    sintonia::log::error(std::string("sintonia-controller: --state-dir ") + e.file().string() + ": " + e.what());
    return 2;
  } catch (const std::exception& e) {
    sintonia::log::error(std::string("sintonia-controller: ") + e.what());
    return 2;
  }
  sd::install_stop_signals();
  try {
    tconfig.participant_name = service_id;
    auto transport = st::make_transport(tconfig);
    std::optional<sc::ControllerNode> node;
    try {
      node.emplace(*transport, assets, store ? &*store : nullptr, service_id);
    } catch (const sc::StoreError& e) {
      sintonia::log::error(std::string("sintonia-controller: gain store ") + e.file().string() + ": " + e.what());
      return 2;
    }
    sd::Heartbeat heartbeat(*transport, service_id, "controller", std::string(st::to_string(tconfig.backend)));
    node->start();
    std::cout << "READY controller assets=" << assets.size() << std::endl;
    while (!sd::stop_requested()) {
      heartbeat.tick([&] {
        const sc::ControllerCounters c = node->counters();
        return std::vector<sintonia::wire::NamedValue>{{"steps", static_cast<double>(c.steps)},
                                                       {"repeats", static_cast<double>(c.repeats)},
                                                       {"ignored", static_cast<double>(c.ignored)},
                                                       {"plant_restarts", static_cast<double>(c.plant_restarts)},
                                                       {"gain_requests", static_cast<double>(c.gain_requests)},
                                                       {"experiment_commands", static_cast<double>(c.experiment_commands)},
                                                       {"overloaded", static_cast<double>(c.overloaded)},
                                                       {"failed_writes", static_cast<double>(c.failed_writes)},
                                                       {"sample_readers", static_cast<double>(c.sample_readers)}};
      });
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    node->stop();  // returns when the last sample batches are acknowledged (or after 10 s)
    const sc::ControllerCounters c = node->counters();
    std::cout << "STOPPED controller steps=" << c.steps << " repeats=" << c.repeats << " ignored=" << c.ignored
              << " gain_requests=" << c.gain_requests << " failed_writes=" << c.failed_writes
              << " retried_writes=" << c.retried_writes << std::endl;
  } catch (const st::TransportError& e) {
    sintonia::log::error(std::string("sintonia-controller: ") + e.what());
    return 1;
  } catch (const std::invalid_argument& e) {
    sintonia::log::error(std::string("sintonia-controller: ") + e.what());
    return 2;
  }
  return 0;
}
