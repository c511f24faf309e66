// sintonia-plantsim: the plant simulator daemon. Hosts every [plant <asset>] of a fleet file.
//   sintonia-plantsim --config FILE [--clock lockstep|realtime] [--steps N] [--republish-ms MS]
//                     [--duration-s S] [--service-id ID] [--cpu-latency-us US] <transport flags>
// Exit codes: 0 stopped by SIGINT/SIGTERM or run complete; 2 bad flags or configuration (one line
// on stderr naming the flag, or the file, line and key); 1 transport failure.
#include <chrono>
#include <iostream>
#include <optional>
#include <thread>

#include "sintonia/daemon/daemon.h"
#include "sintonia/log/log.h"
#include "sintonia/transport/flags.h"
#include "sintonia/plantsim/plant_node.h"

namespace {

constexpr const char* kUsage =
    "usage: sintonia-plantsim --config FILE [options] [transport flags]\n"
    "  --config FILE          fleet file; its [plant <asset>] sections are hosted\n"
    "  --clock lockstep|realtime  simulated time driven by actuations (default) or wall time at Ts\n"
    "  --steps N              lockstep: stop each plant after y(N) and exit when all are done\n"
    "  --republish-ms MS      lockstep: republish y(k) after MS without its actuation (default 100)\n"
    "  --duration-s S         realtime: run S seconds, then exit (default: until stopped)\n"
    "  --service-id ID        heartbeat identity (default plantsim)\n";

}  // namespace

int main(int argc, char** argv) {
  namespace st = sintonia::transport;
  namespace ps = sintonia::plantsim;
  namespace sd = sintonia::daemon;
  std::vector<std::string> args(argv + 1, argv + argc);
  st::Config tconfig;
  ps::PlantNodeOptions options;
  std::string config_path, service_id = "plantsim";
  std::vector<ps::PlantSpec> specs;
  std::optional<sd::CpuLatencyRequest> cpu_latency;
  try {
    tconfig = st::parse_transport_flags(args);
    const auto flags = sd::parse_flags(args, {"--config", "--clock", "--steps", "--republish-ms", "--duration-s",
                                              "--service-id", "--cpu-latency-us"});
    if (!flags) {
      std::cout << kUsage << sd::kCpuLatencyFlagHelp << st::kTransportFlagsHelp;
      return 0;
    }
    for (const auto& [a, v] : *flags) {
      if (a == "--config") config_path = v;
      else if (a == "--clock") options.clock = ps::parse_clock(v);
      else if (a == "--steps") options.steps = static_cast<std::int64_t>(sd::parse_number(a, v));
      else if (a == "--republish-ms") options.republish_ms = static_cast<int>(sd::parse_number(a, v));
      else if (a == "--duration-s") options.duration_s = sd::parse_number(a, v);
      else if (a == "--cpu-latency-us") cpu_latency.emplace(sd::parse_cpu_latency_us(v));
      else service_id = v;
    }
    if (config_path.empty()) throw std::invalid_argument("--config FILE is required");
    if (options.republish_ms < 1) throw std::invalid_argument("--republish-ms must be >= 1");
    if (options.duration_s < 0) throw std::invalid_argument("--duration-s must be >= 0");
    specs = ps::plant_specs_from(sintonia::fleet::read_fleet_file(config_path));
  } catch (const std::exception& e) {
    sintonia::log::error(std::string("sintonia-plantsim: ") + e.what());
    return 2;
  }
  sd::install_stop_signals();
  try {
    tconfig.participant_name = service_id;
    auto transport = st::make_transport(tconfig);
    ps::PlantNode node(*transport, specs, options);
    sd::Heartbeat heartbeat(*transport, service_id, "plantsim", std::string(st::to_string(tconfig.backend)));
    node.start();
    std::cout << "READY plantsim plants=" << specs.size() << std::endl;
    while (!sd::stop_requested() && !node.done()) {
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
    node.stop();
    for (const auto& r : node.reports()) std::cout << ps::format_report(r, options.clock) << "\n";
    std::cout << "STOPPED plantsim" << std::endl;
  } catch (const st::TransportError& e) {
    sintonia::log::error(std::string("sintonia-plantsim: ") + e.what());
    return 1;
  } catch (const std::invalid_argument& e) {
    sintonia::log::error(std::string("sintonia-plantsim: ") + e.what());
    return 2;
  }
  return 0;
}
