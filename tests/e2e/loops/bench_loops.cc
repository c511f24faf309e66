// Loop benchmark (not a test): the lockstep closed loop across two processes (plantsim and
// controller daemons) on every vendor pair, beside the raw reliable ping-pong of the same pair
// measured in the same run (bench/pingpong.h, against bench_transport's pong peer).
//   bench_loops [--steps N] [--pings N] [--realtime-s S] [--pairs all|fast/fast,...]
//               [--cpu-latency-us US] [--security DIR]
// --security DIR (sintonia-pki DIR add controller plantsim bench bench-peer): each pair runs
// unsecured, then with DDS Security, in the same run.
// Lockstep: one CSTR loop (cheap plant), plantsim --steps N; its "PLANT" line gives steps/s and
// the per-step latency y(k) published → u(k) received (median, p99, over k ≥ 100).
// Real time (--realtime-s S > 0): a 1 kHz quadcopter loop for S seconds on Cyclone; missed
// deadlines and late actuations.
// --cpu-latency-us US: the run (ping-pong included) holds a PM QoS wake-up latency bound, and both
// daemons are given the same flag (see BENCHMARKS.md for why 0 matters on this VM).
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <optional>
#include <regex>
#include <thread>

#include "sintonia/daemon/daemon.h"
#include "harness.h"
#include "pingpong.h"

namespace sintonia::testing::loops {
namespace {

constexpr const char* kLockstepConf = R"(
[plant cstr-b]
kind = cstr
ts_s = 0.1
substeps = 1

[asset cstr-b]
levels = concentration
reference = square
reference_offset = 0.25
reference_amplitude = 0.02
reference_period_s = 20
batch = 100

[loop cstr-b concentration]
structure = pi
ts_s = 0.1
gains = rho varrho
initial = 0.5 0.2
min = -10 -10
max = 10 10
u_min = 0
u_max = 5
measure = 0
)";

constexpr const char* kRealtimeConf = R"(
[plant quad-rt]
kind = quadcopter
ts_s = 0.001

[asset quad-rt]
levels = rate
reference = square
reference_amplitude = 1
reference_period_s = 1
batch = 100

[loop quad-rt rate]
structure = p
ts_s = 0.001
gains = kp
initial = 0.05
min = 0
max = 1
measure = 0
)";

double field(const std::string& text, const std::string& name) {
  std::smatch m;
  if (!std::regex_search(text, m, std::regex(name + "=([-0-9.e+]+)"))) return -1;
  return std::stod(m[1]);
}

int run(long steps, int pings, double realtime_s, const std::string& pairs, const std::string& cpu_latency,
        const std::string& security) {
  TempDir dir;
  std::optional<daemon::CpuLatencyRequest> held;
  std::vector<std::string> daemon_flags;
  if (!cpu_latency.empty()) {
    held.emplace(daemon::parse_cpu_latency_us(cpu_latency));
    daemon_flags = {"--cpu-latency-us", cpu_latency};
  }
  const std::string latency =
      cpu_latency.empty() ? "no cpu latency request" : "cpu wake-up latency <= " + cpu_latency + " us";
  std::printf("Sintonia lockstep loop, plantsim and controller as two processes, loopback, %ld steps (CSTR PI loop), "
              "%s\n",
              steps, latency.c_str());
  std::printf("%-16s %8s %12s %12s %12s | %12s %12s | %10s\n", "plant/ctrl", "security", "steps/s", "step p50us",
              "step p99us", "rtt p50us", "rtt p99us", "step/rtt");
  std::vector<std::string> runs{""};  // the security directory of each run; "" unsecured
  if (!security.empty()) runs.push_back(security);
  const std::pair<const char*, const char*> all[] = {
      {"fast", "fast"}, {"cyclone", "cyclone"}, {"fast", "cyclone"}, {"cyclone", "fast"}};
  for (auto [a, b] : all) for (const std::string& sec : runs) {
    const std::string name = std::string(a) + "/" + b;
    if (pairs != "all" && pairs.find(name) == std::string::npos) continue;
    Fleet fleet;
    fleet.security = sec;
    fleet.config_path = dir.write("lockstep.conf", kLockstepConf);
    std::string plant_line;
    {
      auto controller = fleet.controller(b, daemon_flags);
      if (!wait_for_output(*controller, "READY", 30s)) {
        std::printf("%-16s controller did not start: %s\n", name.c_str(), controller->err().c_str());
        continue;
      }
      std::vector<std::string> plant_flags = daemon_flags;
      plant_flags.insert(plant_flags.end(), {"--steps", std::to_string(steps)});
      auto plantsim = fleet.plantsim(a, plant_flags);
      if (!plantsim->wait(300s)) {
        std::printf("%-16s plantsim did not finish\n", name.c_str());
        continue;
      }
      plant_line = plantsim->out();
      controller->stop();
    }
    st::bench::Latency rtt;
    {
      std::vector<std::string> pong_args{BENCH_TRANSPORT_BIN, "pong", "--vendor", b, "--domain",
                                         std::to_string(fleet.lease.id()), "--partition", "bench"};
      for (auto& f : security_flags(sec)) pong_args.push_back(f);
      if (!sec.empty()) pong_args.insert(pong_args.end(), {"--identity", "bench-peer"});
      ChildProcess pong(pong_args);
      if (wait_for_output(pong, "READY", 20s)) {
        st::Config c;
        c.backend = st::parse_backend(a);
        c.domain_id = fleet.lease.id();
        c.partition = "bench";
        c.identity = "bench";
        c.security_dir = sec;
        c.insecure = sec.empty();
        auto t = st::make_transport(c);
        rtt = st::bench::measure_pingpong(*t, pings);
      }
    }
    const double p50 = field(plant_line, "step_p50_us");
    std::printf("%-16s %8s %12.0f %12.1f %12.1f | %12.1f %12.1f | %10.2f\n", name.c_str(), sec.empty() ? "off" : "on",
                field(plant_line, "steps_per_s"), p50, field(plant_line, "step_p99_us"), rtt.median_us, rtt.p99_us,
                rtt.median_us > 0 ? p50 / rtt.median_us : 0.0);
    std::fflush(stdout);
  }
  if (realtime_s > 0) {
    Fleet fleet;
    fleet.config_path = dir.write("realtime.conf", kRealtimeConf);
    auto controller = fleet.controller("cyclone", daemon_flags);
    if (wait_for_output(*controller, "READY", 30s)) {
      std::vector<std::string> plant_flags = daemon_flags;
      plant_flags.insert(plant_flags.end(), {"--clock", "realtime", "--duration-s", std::to_string(realtime_s)});
      auto plantsim = fleet.plantsim("cyclone", plant_flags);
      plantsim->wait(std::chrono::milliseconds(static_cast<long>(realtime_s * 1000) + 60000));
      std::smatch m;
      const std::string out = plantsim->out();
      std::printf("real time, 1 kHz quadcopter rate loop, cyclone/cyclone, %.0f s:\n", realtime_s);
      if (std::regex_search(out, m, std::regex("PLANT [^\\n]*"))) std::printf("  %s\n", m[0].str().c_str());
      else std::printf("  plantsim output: %s %s\n", out.c_str(), plantsim->err().c_str());
      controller->stop();
    }
  }
  return 0;
}

}  // namespace
}  // namespace sintonia::testing::loops

int main(int argc, char** argv) {
  long steps = 100000;
  int pings = 20000;
  double realtime_s = 0;
  std::string pairs = "all", cpu_latency, security;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i], v = argv[i + 1];
    if (a == "--steps") steps = std::stol(v);
    else if (a == "--pings") pings = std::stoi(v);
    else if (a == "--realtime-s") realtime_s = std::stod(v);
    else if (a == "--pairs") pairs = v;
    else if (a == "--cpu-latency-us") cpu_latency = v;
    else if (a == "--security") security = v;
    else {
      std::cerr << "usage: bench_loops [--steps N] [--pings N] [--realtime-s S] [--pairs all|fast/cyclone,...] "
                   "[--cpu-latency-us US] [--security DIR]\n";
      return 2;
    }
  }
  try {
    return sintonia::testing::loops::run(steps, pings, realtime_s, pairs, cpu_latency, security);
  } catch (const std::exception& e) {
    std::cerr << "bench_loops: " << e.what() << "\n";
    return 2;
  }
}
