// sintonia-controller: the controller daemon. Hosts every [asset]/[loop] of a fleet file.
//   sintonia-controller --config FILE [--state-dir DIR] [--clock lockstep|realtime]
//                       [--service-id ID] [--cpu-latency-us US] <transport flags>
// The loops are stepped by the plant's samples in both clocks (the plant owns time); --clock is
// accepted so both daemons of a fleet take the same flags.
// Exit codes (daemon::run): 0 stopped by SIGINT/SIGTERM; 2 bad flags, configuration or gain store
// (one line on stderr naming the flag, or the file, line and key); 1 transport failure.
#include <chrono>
#include <iostream>
#include <optional>
#include <thread>

#include "sintonia/controller/controller_node.h"
#include "sintonia/daemon/daemon.h"
#include "sintonia/daemon/run.h"
#include "sintonia/daemon/systemd_notify.h"

int main(int argc, char** argv) {
  namespace st = sintonia::transport;
  namespace sc = sintonia::controller;
  namespace sd = sintonia::daemon;
  std::string config_path, state_dir, service_id = "controller";
  std::vector<sc::AssetConfig> assets;
  std::optional<sc::GainStore> store;
  std::optional<sd::CpuLatencyRequest> cpu_latency;
  sd::Service s;
  s.program = "sintonia-controller";
  s.synopsis = "--config FILE [options] [transport flags]";
  s.description = "The controller daemon: hosts the [asset]/[loop] sections of a fleet file.";
  s.flags = [&](CLI::App& app) {
    app.add_option("--config", config_path, "fleet file; its [asset]/[loop] sections are hosted")->type_name("FILE");
    app.add_option("--state-dir", state_dir,
                   "durable gain store (committed history per loop); without it commits live in memory only")
        ->type_name("DIR");
    app.add_option_function<std::string>(
           "--clock",
           [&](const std::string& v) {
             if (v != "lockstep" && v != "realtime")
               throw std::invalid_argument("--clock must be lockstep or realtime (got \"" + v + "\")");
           },
           "accepted for symmetry with plantsim (the plant owns time)")
        ->type_name("lockstep|realtime");
    app.add_option("--service-id", service_id, "heartbeat and reply identity (default controller)")->type_name("ID");
    sd::add_cpu_latency_flag(app, cpu_latency);
  };
  s.configure = [&] {
    if (config_path.empty()) throw std::invalid_argument("--config FILE is required");
    assets = sc::controller_assets_from(sintonia::fleet::read_fleet_file(config_path));
    try {
      if (!state_dir.empty()) store.emplace(state_dir);
    } catch (const sc::StoreError& e) {
      throw std::invalid_argument("--state-dir " + e.file().string() + ": " + e.what());
    }
  };
  s.serve = [&](st::Config& tconfig) {
    tconfig.participant_name = service_id;
    auto transport = st::make_transport(tconfig);
    std::optional<sc::ControllerNode> node;
    try {
      // Secured, identities are proven: gains change by a tuner's job or an operator's rollback.
      node.emplace(*transport, assets, store ? &*store : nullptr, service_id, !tconfig.security_dir.empty());
    } catch (const sc::StoreError& e) {
      throw std::invalid_argument("gain store " + e.file().string() + ": " + e.what());
    }
    sd::Heartbeat heartbeat(*transport, service_id, "controller", std::string(st::to_string(tconfig.backend)));
    node->start();
    sd::ready("READY controller assets=" + std::to_string(assets.size()));
    sd::Watchdog watchdog;
    while (!sd::stop_requested()) {
      watchdog.tick();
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
                                                       {"sample_readers", static_cast<double>(c.sample_readers)},
                                                       {"event_readers", static_cast<double>(c.event_readers)}};
      });
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    sd::notify("STOPPING=1");
    node->stop();  // returns when the last sample batches are acknowledged (or after 10 s)
    const sc::ControllerCounters c = node->counters();
    std::cout << "STOPPED controller steps=" << c.steps << " repeats=" << c.repeats << " ignored=" << c.ignored
              << " gain_requests=" << c.gain_requests << " failed_writes=" << c.failed_writes
              << " retried_writes=" << c.retried_writes << std::endl;
    return 0;
  };
  return sd::run(s, argc, argv);
}
