// sintonia-plantsim: the plant simulator daemon. Hosts every [plant <asset>] of a fleet file.
//   sintonia-plantsim --config FILE [--clock lockstep|realtime] [--steps N] [--republish-ms MS]
//                     [--duration-s S] [--service-id ID] <transport flags>
// Exit codes: 0 stopped by SIGINT/SIGTERM or run complete; 2 bad flags or configuration (one line
// on stderr naming the flag, or the file, line and key); 1 transport failure.
#include <signal.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <thread>

#include "flags.h"
#include "sintonia/plantsim/plant_node.h"
#include "topics.h"

namespace {

std::atomic<bool> g_stop{false};

constexpr const char* kUsage =
    "usage: sintonia-plantsim --config FILE [options] [transport flags]\n"
    "  --config FILE          fleet file; its [plant <asset>] sections are hosted\n"
    "  --clock lockstep|realtime  simulated time driven by actuations (default) or wall time at Ts\n"
    "  --steps N              lockstep: stop each plant after y(N) and exit when all are done\n"
    "  --republish-ms MS      lockstep: republish y(k) after MS without its actuation (default 100)\n"
    "  --duration-s S         realtime: run S seconds, then exit (default: until stopped)\n"
    "  --service-id ID        heartbeat identity (default plantsim)\n";

std::int64_t wall_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

double parse_number(const std::string& flag, const std::string& v) {
  try {
    std::size_t used = 0;
    const double d = std::stod(v, &used);
    if (used == v.size()) return d;
  } catch (const std::exception&) {
  }
  throw std::invalid_argument(flag + " must be a number (got \"" + v + "\")");
}

}  // namespace

int main(int argc, char** argv) {
  namespace st = sintonia::transport;
  namespace ps = sintonia::plantsim;
  std::vector<std::string> args(argv + 1, argv + argc);
  st::Config tconfig;
  ps::PlantNodeOptions options;
  std::string config_path, service_id = "plantsim";
  std::vector<ps::PlantSpec> specs;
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
      else if (a == "--clock") options.clock = ps::parse_clock(v);
      else if (a == "--steps") options.steps = static_cast<std::int64_t>(parse_number(a, v));
      else if (a == "--republish-ms") options.republish_ms = static_cast<int>(parse_number(a, v));
      else if (a == "--duration-s") options.duration_s = parse_number(a, v);
      else if (a == "--service-id") service_id = v;
      else throw std::invalid_argument("unknown flag " + a);
    }
    if (config_path.empty()) throw std::invalid_argument("--config FILE is required");
    if (options.republish_ms < 1) throw std::invalid_argument("--republish-ms must be >= 1");
    if (options.duration_s < 0) throw std::invalid_argument("--duration-s must be >= 0");
    specs = ps::plant_specs_from(sintonia::fleet::read_fleet_file(config_path));
  } catch (const std::exception& e) {
    std::cerr << "sintonia-plantsim: " << e.what() << "\n";
    return 2;
  }
  signal(SIGINT, [](int) { g_stop = true; });
  signal(SIGTERM, [](int) { g_stop = true; });
  try {
    tconfig.participant_name = service_id;
    auto transport = st::make_transport(tconfig);
    ps::PlantNode node(*transport, specs, options);
    st::Writer<sintonia::wire::Heartbeat> heartbeat(*transport, st::topics::heartbeats());
    node.start();
    std::cout << "READY plantsim plants=" << specs.size() << std::endl;
    sintonia::wire::Heartbeat hb;
    hb.service_id = service_id;
    hb.service_kind = "plantsim";
    hb.vendor = std::string(st::to_string(tconfig.backend));
    hb.started_ns = wall_ns();
    auto next_beat = std::chrono::steady_clock::now();
    while (!g_stop && !node.done()) {
      if (std::chrono::steady_clock::now() >= next_beat) {
        hb.stamp_ns = wall_ns();
        hb.counters.clear();
        for (const auto& r : node.reports()) {
          hb.counters.push_back({r.asset_id + ".steps", static_cast<double>(r.steps)});
          hb.counters.push_back({r.asset_id + ".missed_deadlines", static_cast<double>(r.realtime.missed_deadlines)});
          hb.counters.push_back({r.asset_id + ".republished", static_cast<double>(r.republished)});
        }
        heartbeat.write(hb);
        ++hb.seq;
        next_beat += std::chrono::seconds(1);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    node.stop();
    for (const auto& r : node.reports()) std::cout << ps::format_report(r, options.clock) << "\n";
    std::cout << "STOPPED plantsim" << std::endl;
  } catch (const st::TransportError& e) {
    std::cerr << "sintonia-plantsim: " << e.what() << "\n";
    return 1;
  } catch (const std::invalid_argument& e) {
    std::cerr << "sintonia-plantsim: " << e.what() << "\n";
    return 2;
  }
  return 0;
}
