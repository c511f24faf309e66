// Transport benchmark: ping-pong round trip and one-way throughput over loopback, for every vendor
// pairing, printed beside Cyclone's own ddsperf figures measured in the same run.
//   bench_transport [--pings N] [--seconds S] [--security DIR]   the whole matrix (spawns its
//       peers), without DDS Security and, given DIR (sintonia-pki ... add bench bench-peer), with it
//   bench_transport pong|sink <transport flags> [--batch B]   a peer (used by the matrix)
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include "domain.h"
#include "sintonia/transport/flags.h"
#include "process.h"
#include "pingpong.h"
#include "security_flags.h"
#include "sintonia/transport/typed.h"

namespace st = sintonia::transport;
namespace sw = sintonia::wire;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

namespace {

std::atomic<bool> g_stop{false};
std::string g_self;
std::string g_security;  // the matrix's current DDS Security directory; empty: --insecure

sw::SampleBatch batch_sample(std::uint64_t first_seq, std::size_t count) {
  sw::SampleBatch b;
  b.asset_id = "bench";
  b.loop_id = "rate";
  b.first_seq = first_seq;
  b.reference.assign(count, 1.0);
  b.measurement.assign(count, 0.5);
  b.control.assign(count, 0.1);
  b.schedule.assign(count, 0.0);
  return b;
}

int run_pong(st::Transport& t) {
  st::Writer<sw::LoopSample> pong(t, st::bench::pong_topic());
  st::Subscription<sw::LoopSample> ping(t, st::bench::ping_topic(), [&](const sw::LoopSample& s) { pong.write(s); });
  std::cout << "READY" << std::endl;
  while (!g_stop) std::this_thread::sleep_for(20ms);
  return 0;
}

int run_sink(st::Transport& t, std::size_t batch) {
  std::atomic<std::uint64_t> received{0}, lost{0}, next{0};
  auto count = [&](std::uint64_t first, std::uint64_t n) {
    const std::uint64_t expected = next.load();
    if (first > expected) lost += first - expected;
    next = first + n;
    received += n;
  };
  std::shared_ptr<void> holder;
  if (batch == 1) {
    holder = std::make_shared<st::Subscription<sw::LoopSample>>(
        t, st::topic<sw::LoopSample>("bench/stream", st::QosClass::kStreamReliable, 1000),
        [&](const sw::LoopSample& s) { count(s.seq, 1); });
  } else {
    holder = std::make_shared<st::Subscription<sw::SampleBatch>>(
        t, st::topic<sw::SampleBatch>("bench/batches", st::QosClass::kStreamReliable, 1000),
        [&](const sw::SampleBatch& b) { count(b.first_seq, b.reference.size()); });
  }
  std::cout << "READY" << std::endl;
  while (!g_stop) std::this_thread::sleep_for(20ms);
  std::cout << "RECEIVED " << received << " LOST " << lost << std::endl;
  return 0;
}

struct Throughput {
  double sent_per_s = 0, received_per_s = 0;
  std::uint64_t lost = 0;
};

Throughput measure_throughput(st::Transport& t, sintonia::testing::ChildProcess& sink, double seconds, std::size_t batch) {
  std::uint64_t sent = 0;
  Clock::time_point start;
  if (batch == 1) {
    st::Writer<sw::LoopSample> w(t, st::topic<sw::LoopSample>("bench/stream", st::QosClass::kStreamReliable, 1000));
    if (!w.wait_for_readers(1, 20s)) return {};
    std::this_thread::sleep_for(1500ms);
    start = Clock::now();
    while (Clock::now() - start < std::chrono::duration<double>(seconds)) {
      if (w.write(st::bench::ping_sample(sent))) ++sent;
    }
  } else {
    st::Writer<sw::SampleBatch> w(t, st::topic<sw::SampleBatch>("bench/batches", st::QosClass::kStreamReliable, 1000));
    if (!w.wait_for_readers(1, 20s)) return {};
    std::this_thread::sleep_for(1500ms);
    start = Clock::now();
    while (Clock::now() - start < std::chrono::duration<double>(seconds)) {
      if (w.write(batch_sample(sent, batch))) sent += batch;
    }
  }
  const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
  std::this_thread::sleep_for(1000ms);  // let the reliable tail arrive before asking for the count
  sink.stop();
  std::smatch m;
  const std::string out = sink.out();
  if (!std::regex_search(out, m, std::regex(R"(RECEIVED (\d+) LOST (\d+))"))) return {};
  return {sent / elapsed, std::stod(m[1]) / elapsed, std::stoull(m[2])};
}

std::vector<std::string> peer_args(const std::string& mode, const std::string& vendor, int domain, const std::string& extra = "") {
  std::vector<std::string> a{g_self, mode, "--vendor", vendor, "--domain", std::to_string(domain), "--partition", "bench"};
  for (const auto& s : sintonia::testing::security_flags(g_security)) a.push_back(s);
  if (!g_security.empty()) a.insert(a.end(), {"--identity", "bench-peer"});
  if (!extra.empty()) {
    a.push_back("--batch");
    a.push_back(extra);
  }
  return a;
}

std::unique_ptr<st::Transport> local(const std::string& vendor, int domain) {
  st::Config c;
  c.backend = st::parse_backend(vendor);
  c.domain_id = domain;
  c.partition = "bench";
  c.identity = "bench";
  c.security_dir = g_security;
  c.insecure = g_security.empty();
  return st::make_transport(c);
}

bool wait_ready(sintonia::testing::ChildProcess& p) {
  return st::wait_until([&] { return p.out().find("READY") != std::string::npos; }, 20s);
}

// Runs ddsperf ping/pong and pub/sub (64-byte KS samples, reliable) on loopback; returns its lines.
void ddsperf_reference(int domain, double seconds) {
  const std::string uri = "CYCLONEDDS_URI=file://" SINTONIA_DEPLOY_DIR "/cyclonedds_loopback.xml";
  const std::string d = std::to_string(domain);
  const std::string dur = std::to_string(static_cast<int>(seconds) + 1);
  auto run = [&](const std::string& bg, const std::string& fg, const std::string& pattern) {
    const std::string cmd = "sh -c '" + uri + " ddsperf -i " + d + " -D " + std::to_string(std::stoi(dur) + 2) + " " + bg +
                            " >/dev/null 2>&1 & sleep 0.5; " + uri + " ddsperf -i " + d + " -D " + dur + " " + fg +
                            " 2>&1; wait' | grep -E '" + pattern + "' | tail -1";
    FILE* p = popen(cmd.c_str(), "r");
    char line[512];
    std::string last;
    while (p && fgets(line, sizeof line, p)) last = line;
    if (p) pclose(p);
    return last;
  };
  std::cout << "ddsperf ping/pong (cyclone, size 64, reliable): "
            << run("pong", "ping size 64", " 50% ") ;
  std::cout << "ddsperf pub/sub   (cyclone, size 64, reliable): "
            << run("pub size 64", "sub", "rate");
}

int run_matrix(int pings, double seconds) {
  sintonia::testing::DomainLease lease;
  const int d = lease.id();
  const std::pair<const char*, const char*> pairs[] = {
      {"fast", "fast"}, {"cyclone", "cyclone"}, {"fast", "cyclone"}, {"cyclone", "fast"}};
  std::printf("Sintonia transport, loopback, %d pings (LoopSample, 64 B), %.1f s per throughput run, DDS Security %s\n",
              pings, seconds, g_security.empty() ? "off" : "on (ENCRYPT)");
  std::printf("%-18s %10s %10s %10s | %12s %12s %8s | %14s %8s | %6s\n", "writer->reader", "rtt p50us", "p99us",
              "maxus", "sent/s", "recv/s", "lost", "batch100 rcv/s", "lost", "wall s");
  for (auto [a, b] : pairs) {
    const auto pair_start = Clock::now();
    st::bench::Latency lat;
    {
      sintonia::testing::ChildProcess pong(peer_args("pong", b, d));
      if (wait_ready(pong)) {
        auto t = local(a, d);
        lat = st::bench::measure_pingpong(*t, pings);
      }
    }
    Throughput single, batched;
    {
      sintonia::testing::ChildProcess sink(peer_args("sink", b, d, "1"));
      if (wait_ready(sink)) {
        auto t = local(a, d);
        single = measure_throughput(*t, sink, seconds, 1);
      }
    }
    {
      sintonia::testing::ChildProcess sink(peer_args("sink", b, d, "100"));
      if (wait_ready(sink)) {
        auto t = local(a, d);
        batched = measure_throughput(*t, sink, seconds, 100);
      }
    }
    std::printf("%-18s %10.1f %10.1f %10.1f | %12.0f %12.0f %8llu | %14.0f %8llu | %6.1f\n",
                (std::string(a) + "->" + b).c_str(), lat.median_us, lat.p99_us, lat.max_us, single.sent_per_s,
                single.received_per_s, static_cast<unsigned long long>(single.lost), batched.received_per_s,
                static_cast<unsigned long long>(batched.lost),
                std::chrono::duration<double>(Clock::now() - pair_start).count());
    std::fflush(stdout);
  }
  if (g_security.empty()) ddsperf_reference(d, seconds);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  signal(SIGTERM, [](int) { g_stop = true; });
  g_self = argv[0];
  std::vector<std::string> args(argv + 1, argv + argc);
  try {
    if (!args.empty() && (args[0] == "pong" || args[0] == "sink")) {
      const std::string mode = args[0];
      args.erase(args.begin());
      st::Config c = st::parse_transport_flags(args);
      std::size_t batch = 1;
      if (args.size() == 2 && args[0] == "--batch") batch = std::stoul(args[1]);
      auto t = st::make_transport(c);
      return mode == "pong" ? run_pong(*t) : run_sink(*t, batch);
    }
    int pings = 5000;
    double seconds = 3;
    std::string security;
    for (std::size_t i = 0; i + 1 < args.size(); i += 2) {
      if (args[i] == "--pings") pings = std::stoi(args[i + 1]);
      else if (args[i] == "--seconds") seconds = std::stod(args[i + 1]);
      else if (args[i] == "--security") security = args[i + 1];
      else throw std::invalid_argument("unknown option " + args[i]);
    }
    const int rc = run_matrix(pings, seconds);
    if (rc != 0 || security.empty()) return rc;
    g_security = security;
    return run_matrix(pings, seconds);
  } catch (const std::exception& e) {
    std::cerr << "bench_transport: " << e.what() << "\n";
    return 2;
  }
}
