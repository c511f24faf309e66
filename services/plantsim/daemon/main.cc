// sintonia-plantsim: the plant simulator daemon. Hosts every [plant <asset>] of a fleet file.
//   sintonia-plantsim --config FILE [--clock lockstep|realtime] [--steps N] [--republish-ms MS]
//                     [--duration-s S] [--service-id ID] [--cpu-latency-us US] <transport flags>
// Exit codes (daemon::run): 0 stopped by SIGINT/SIGTERM or run complete; 2 bad flags or
// configuration (one line on stderr naming the flag, or the file, line and key); 1 transport failure.
#include <chrono>
#include <iostream>
#include <optional>
#include <thread>

#include "sintonia/daemon/daemon.h"
#include "sintonia/daemon/run.h"
#include "sintonia/daemon/systemd_notify.h"
#include "sintonia/plantsim/plant_node.h"

int main(int argc, char** argv) {
  namespace st = sintonia::transport;
  namespace ps = sintonia::plantsim;
  namespace sd = sintonia::daemon;
  namespace ca = sintonia::cli_args;
  ps::PlantNodeOptions options;
  std::string config_path, service_id = "plantsim";
  std::vector<ps::PlantSpec> specs;
  std::optional<sd::CpuLatencyRequest> cpu_latency;
  sd::Service s;
  s.program = "sintonia-plantsim";
  s.synopsis = "--config FILE [options] [transport flags]";
  s.description = "The plant simulator daemon: hosts the [plant <asset>] sections of a fleet file.";
  s.flags = [&](CLI::App& app) {
    app.add_option("--config", config_path, "fleet file; its [plant <asset>] sections are hosted")->type_name("FILE");
    app.add_option_function<std::string>(
           "--clock", [&](const std::string& v) { options.clock = ps::parse_clock(v); },
           "simulated time driven by actuations (default) or wall time at Ts")
        ->type_name("lockstep|realtime");
    app.add_option_function<std::string>(
           "--steps", [&](const std::string& v) { options.steps = static_cast<std::int64_t>(ca::number("--steps", v)); },
           "lockstep: stop each plant after y(N) and exit when all are done")
        ->type_name("N");
    app.add_option_function<std::string>(
           "--republish-ms",
           [&](const std::string& v) { options.republish_ms = static_cast<int>(ca::number("--republish-ms", v)); },
           "lockstep: republish y(k) after MS without its actuation (default 100)")
        ->type_name("MS");
    ca::add_number(app, "--duration-s", options.duration_s, "realtime: run S seconds, then exit (default: until stopped)")
        ->type_name("S");
    app.add_option("--service-id", service_id, "heartbeat identity (default plantsim)")->type_name("ID");
    sd::add_cpu_latency_flag(app, cpu_latency);
  };
  s.configure = [&] {
    if (config_path.empty()) throw std::invalid_argument("--config FILE is required");
    if (options.republish_ms < 1) throw std::invalid_argument("--republish-ms must be >= 1");
    if (options.duration_s < 0) throw std::invalid_argument("--duration-s must be >= 0");
    specs = ps::plant_specs_from(sintonia::fleet::read_fleet_file(config_path));
  };
  s.serve = [&](st::Config& tconfig) {
    tconfig.participant_name = service_id;
    auto transport = st::make_transport(tconfig);
    ps::PlantNode node(*transport, specs, options);
    sd::Heartbeat heartbeat(*transport, service_id, "plantsim", std::string(st::to_string(tconfig.backend)));
    node.start();
    sd::ready("READY plantsim plants=" + std::to_string(specs.size()));
    sd::Watchdog watchdog;
    while (!sd::stop_requested() && !node.done()) {
      watchdog.tick();
      heartbeat.tick([&] {
        std::vector<sintonia::wire::NamedValue> counters;
        for (const auto& r : node.reports()) {
          counters.push_back({r.asset_id + ".steps", static_cast<double>(r.steps)});
          counters.push_back({r.asset_id + ".missed_deadlines", static_cast<double>(r.realtime.missed_deadlines)});
          counters.push_back({r.asset_id + ".republished", static_cast<double>(r.republished)});
        }
        return counters;
      });
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    sd::notify("STOPPING=1");
    node.stop();
    for (const auto& r : node.reports()) std::cout << ps::format_report(r, options.clock) << "\n";
    std::cout << "STOPPED plantsim" << std::endl;
    return 0;
  };
  return sd::run(s, argc, argv);
}
