// sintonia-controller: the controller daemon. Hosts every [asset]/[loop] of a fleet file.
//   sintonia-controller --config FILE [--state-dir DIR] [--clock lockstep|realtime]
//                       [--service-id ID] <transport flags>
// The loops are stepped by the plant's samples in both clocks (the plant owns time); --clock is
// accepted so both daemons of a fleet take the same flags.
// Exit codes: 0 stopped by SIGINT/SIGTERM; 2 bad flags, configuration or gain store (one line on
// stderr naming the flag, or the file, line and key); 1 transport failure.
#include <signal.h>

#include <atomic>
#include <chrono>
#include <iostream>
#include <optional>
#include <thread>

#include "flags.h"
#include "sintonia/controller/controller_node.h"
#include "topics.h"

namespace {

std::atomic<bool> g_stop{false};

constexpr const char* kUsage =
    "usage: sintonia-controller --config FILE [options] [transport flags]\n"
    "  --config FILE          fleet file; its [asset]/[loop] sections are hosted\n"
    "  --state-dir DIR        durable gain store (committed history per loop); without it\n"
    "                         commits live in memory only\n"
    "  --clock lockstep|realtime  accepted for symmetry with plantsim (the plant owns time)\n"
    "  --service-id ID        heartbeat and reply identity (default controller)\n";

std::int64_t wall_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace

int main(int argc, char** argv) {
  namespace st = sintonia::transport;
  namespace sc = sintonia::controller;
  std::vector<std::string> args(argv + 1, argv + argc);
  st::Config tconfig;
  std::string config_path, state_dir, service_id = "controller", clock = "lockstep";
  std::vector<sc::AssetConfig> assets;
  std::optional<sc::GainStore> store;
  try {
    tconfig = st::parse_transport_flags(args);
    for (std::size_t i = 0; i < args.size(); ++i) {
      const std::string& a = args[i];
      if (a == "--help" || a == "-h") {
        std::cout << kUsage << st::kTransportFlagsHelp;
        return 0;
      }
      if (i + 1 >= args.size()) throw std::invalid_argument(a + " needs a value (or is unknown)");
      const std::string& v = args[++i];
      if (a == "--config") config_path = v;
      else if (a == "--state-dir") state_dir = v;
      else if (a == "--service-id") service_id = v;
      else if (a == "--clock") clock = v;
      else throw std::invalid_argument("unknown flag " + a);
    }
    if (clock != "lockstep" && clock != "realtime") {
      throw std::invalid_argument("--clock must be lockstep or realtime (got \"" + clock + "\")");
    }
    if (config_path.empty()) throw std::invalid_argument("--config FILE is required");
    assets = sc::controller_assets_from(sintonia::fleet::read_fleet_file(config_path));
    if (!state_dir.empty()) store.emplace(state_dir);
  } catch (const sc::StoreError& e) {
    std::cerr << "sintonia-controller: --state-dir " << e.file().string() << ": " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "sintonia-controller: " << e.what() << "\n";
    return 2;
  }
  signal(SIGINT, [](int) { g_stop = true; });
  signal(SIGTERM, [](int) { g_stop = true; });
  try {
    tconfig.participant_name = service_id;
    auto transport = st::make_transport(tconfig);
    std::optional<sc::ControllerNode> node;
    try {
      node.emplace(*transport, assets, store ? &*store : nullptr, service_id);
    } catch (const sc::StoreError& e) {
      std::cerr << "sintonia-controller: gain store " << e.file().string() << ": " << e.what() << "\n";
      return 2;
    }
    st::Writer<sintonia::wire::Heartbeat> heartbeat(*transport, st::topics::heartbeats());
    node->start();
    std::cout << "READY controller assets=" << assets.size() << std::endl;
    sintonia::wire::Heartbeat hb;
    hb.service_id = service_id;
    hb.service_kind = "controller";
    hb.vendor = std::string(st::to_string(tconfig.backend));
    hb.started_ns = wall_ns();
    auto next_beat = std::chrono::steady_clock::now();
    while (!g_stop) {
      if (std::chrono::steady_clock::now() >= next_beat) {
        const sc::ControllerCounters c = node->counters();
        hb.stamp_ns = wall_ns();
        hb.counters = {{"steps", static_cast<double>(c.steps)},
                       {"repeats", static_cast<double>(c.repeats)},
                       {"ignored", static_cast<double>(c.ignored)},
                       {"gain_requests", static_cast<double>(c.gain_requests)},
                       {"experiment_commands", static_cast<double>(c.experiment_commands)},
                       {"failed_writes", static_cast<double>(c.failed_writes)}};
        heartbeat.write(hb);
        ++hb.seq;
        next_beat += std::chrono::seconds(1);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    node->stop();
    // The last partial sample batches were just written: give reliable delivery a moment before
    // the participant goes away.
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    const sc::ControllerCounters c = node->counters();
    std::cout << "STOPPED controller steps=" << c.steps << " repeats=" << c.repeats << " ignored=" << c.ignored
              << " gain_requests=" << c.gain_requests << " failed_writes=" << c.failed_writes
              << " retried_writes=" << c.retried_writes << std::endl;
  } catch (const st::TransportError& e) {
    std::cerr << "sintonia-controller: " << e.what() << "\n";
    return 1;
  } catch (const std::invalid_argument& e) {
    std::cerr << "sintonia-controller: " << e.what() << "\n";
    return 2;
  }
  return 0;
}
