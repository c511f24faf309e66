// Loop benchmark (not a test): the lockstep closed loop across two processes (plantsim and
// controller daemons) on every vendor pair, beside the raw reliable ping-pong of the same pair
// measured in the same run (bench_transport's listener-driven logic, with its own pong peer).
//   bench_loops [--steps N] [--pings N] [--realtime-s S] [--pairs all|fast/fast,...]
// Lockstep: one CSTR loop (cheap plant), plantsim --steps N; its "PLANT" line gives steps/s and
// the per-step latency y(k) published → u(k) received (median, p99, over k ≥ 100).
// Real time (--realtime-s S > 0): a 1 kHz quadcopter loop for S seconds on Cyclone; missed
// deadlines and late actuations.
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <regex>
#include <thread>

#include "harness.h"

namespace sintonia::testing::loops {
namespace {

using Clock = std::chrono::steady_clock;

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

struct Latency {
  double median_us = 0, p99_us = 0;
};

// bench_transport's measure_pingpong: each pong's callback records the round trip and sends the
// next ping (64-byte LoopSample, reliable).
Latency pingpong(st::Transport& t, int pings) {
  const int warmup = 200;
  std::vector<double> rtt;
  rtt.reserve(static_cast<std::size_t>(pings));
  std::atomic<int> next{0};
  std::atomic<bool> done{false};
  Clock::time_point sent_at;
  st::Writer<wire::LoopSample> ping(t, st::topic<wire::LoopSample>("bench/ping", st::QosClass::kStreamReliable, 8));
  auto send = [&](int i) {
    wire::LoopSample s;
    s.asset_id = "bench";
    s.loop_id = "rate";
    s.seq = static_cast<std::uint64_t>(i);
    s.reference = 1.0;
    sent_at = Clock::now();
    ping.write(s);
  };
  st::Subscription<wire::LoopSample> pong(
      t, st::topic<wire::LoopSample>("bench/pong", st::QosClass::kStreamReliable, 8), [&](const wire::LoopSample& s) {
        const int i = next.load();
        if (s.seq != static_cast<std::uint64_t>(i)) return;
        if (i >= warmup) rtt.push_back(std::chrono::duration<double, std::micro>(Clock::now() - sent_at).count());
        if (i + 1 == warmup + pings) {
          done = true;
          return;
        }
        next = i + 1;
        send(i + 1);
      });
  if (!ping.wait_for_readers(1, 20s) || !pong.wait_for_writers(1, 20s)) return {};
  std::this_thread::sleep_for(1500ms);
  send(0);
  int last = -1;
  const auto give_up = Clock::now() + 60s;
  while (!done && Clock::now() < give_up) {
    std::this_thread::sleep_for(200ms);
    const int now = next.load();
    if (now == last && !done) send(now);
    last = now;
  }
  if (!done) {
    std::fprintf(stderr, "ping-pong gave up after 60 s at ping %d\n", next.load());
    return {};  // the pong callback may still run: rtt is abandoned, not read
  }
  std::sort(rtt.begin(), rtt.end());
  if (rtt.empty()) return {};
  return {rtt[rtt.size() / 2], rtt[std::min(rtt.size() - 1, rtt.size() * 99 / 100)]};
}

double field(const std::string& text, const std::string& name) {
  std::smatch m;
  if (!std::regex_search(text, m, std::regex(name + "=([-0-9.e+]+)"))) return -1;
  return std::stod(m[1]);
}

int run(long steps, int pings, double realtime_s, const std::string& pairs) {
  TempDir dir;
  std::printf("Sintonia lockstep loop, plantsim and controller as two processes, loopback, %ld steps (CSTR PI loop)\n",
              steps);
  std::printf("%-16s %12s %12s %12s | %12s %12s | %10s\n", "plant/ctrl", "steps/s", "step p50us", "step p99us",
              "rtt p50us", "rtt p99us", "step/rtt");
  const std::pair<const char*, const char*> all[] = {
      {"fast", "fast"}, {"cyclone", "cyclone"}, {"fast", "cyclone"}, {"cyclone", "fast"}};
  for (auto [a, b] : all) {
    const std::string name = std::string(a) + "/" + b;
    if (pairs != "all" && pairs.find(name) == std::string::npos) continue;
    Fleet fleet;
    fleet.config_path = dir.write("lockstep.conf", kLockstepConf);
    std::string plant_line;
    {
      auto controller = fleet.controller(b);
      if (!wait_for_output(*controller, "READY", 30s)) {
        std::printf("%-16s controller did not start: %s\n", name.c_str(), controller->err().c_str());
        continue;
      }
      auto plantsim = fleet.plantsim(a, {"--steps", std::to_string(steps)});
      if (!plantsim->wait(300s)) {
        std::printf("%-16s plantsim did not finish\n", name.c_str());
        continue;
      }
      plant_line = plantsim->out();
      controller->stop();
    }
    Latency rtt;
    {
      ChildProcess pong({BENCH_TRANSPORT_BIN, "pong", "--vendor", b, "--domain", std::to_string(fleet.lease.id()),
                         "--partition", "bench"});
      if (wait_for_output(pong, "READY", 20s)) {
        st::Config c;
        c.backend = st::parse_backend(a);
        c.domain_id = fleet.lease.id();
        c.partition = "bench";
        auto t = st::make_transport(c);
        rtt = pingpong(*t, pings);
      }
    }
    const double p50 = field(plant_line, "step_p50_us");
    std::printf("%-16s %12.0f %12.1f %12.1f | %12.1f %12.1f | %10.2f\n", name.c_str(),
                field(plant_line, "steps_per_s"), p50, field(plant_line, "step_p99_us"), rtt.median_us, rtt.p99_us,
                rtt.median_us > 0 ? p50 / rtt.median_us : 0.0);
    std::fflush(stdout);
  }
  if (realtime_s > 0) {
    Fleet fleet;
    fleet.config_path = dir.write("realtime.conf", kRealtimeConf);
    auto controller = fleet.controller("cyclone");
    if (wait_for_output(*controller, "READY", 30s)) {
      auto plantsim = fleet.plantsim("cyclone", {"--clock", "realtime", "--duration-s", std::to_string(realtime_s)});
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
  std::string pairs = "all";
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i], v = argv[i + 1];
    if (a == "--steps") steps = std::stol(v);
    else if (a == "--pings") pings = std::stoi(v);
    else if (a == "--realtime-s") realtime_s = std::stod(v);
    else if (a == "--pairs") pairs = v;
    else {
      std::cerr << "usage: bench_loops [--steps N] [--pings N] [--realtime-s S] [--pairs all|fast/cyclone,...]\n";
      return 2;
    }
  }
  return sintonia::testing::loops::run(steps, pings, realtime_s, pairs);
}
