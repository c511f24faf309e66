#pragma once
// The raw reliable round trip, listener-driven as ddsperf does it: each pong's callback records the
// round trip and sends the next ping (a 64-byte LoopSample). Shared by bench_transport and by
// bench_loops, which prints it beside the loop's step latency. The topics are kCommand (reliable,
// keep-last), the class of the loop's own plant I/O topics, so the two figures compare like with
// like; a keep-all history would block a pong written from a listener until acknowledgements come.
#include <algorithm>
#include <atomic>
#include <cstdio>
#include <thread>
#include <vector>

#include "sintonia/transport/typed.h"

namespace sintonia::transport::bench {

struct Latency {
  double median_us = 0, p99_us = 0, max_us = 0;
  std::size_t count = 0;  // 0: the measurement failed
};

inline TopicSpec ping_topic() { return topic<wire::LoopSample>("bench/ping", QosClass::kCommand, 8); }
inline TopicSpec pong_topic() { return topic<wire::LoopSample>("bench/pong", QosClass::kCommand, 8); }

inline wire::LoopSample ping_sample(std::uint64_t seq) {
  wire::LoopSample s;
  s.asset_id = "bench";
  s.loop_id = "rate";
  s.seq = seq;
  s.reference = 1.0;
  return s;  // 64 bytes of CDR payload for these strings
}

// `pings` round trips after 200 of warm-up, against a peer that echoes ping_topic() on
// pong_topic(). A lost ping is resent after a quiet 200 ms; gives up (count 0) after 60 s.
inline Latency measure_pingpong(Transport& t, int pings) {
  using Clock = std::chrono::steady_clock;
  using namespace std::chrono_literals;
  const int warmup = 200;
  // Shared with the pong callback, which may still run after a give-up.
  struct Run {
    std::vector<double> rtt;
    std::atomic<int> next{0};
    std::atomic<bool> done{false};
    Clock::time_point sent_at;
  };
  auto run = std::make_shared<Run>();
  run->rtt.reserve(static_cast<std::size_t>(pings));
  Writer<wire::LoopSample> ping(t, ping_topic());
  auto send = [&ping, run](int i) {
    run->sent_at = Clock::now();
    ping.write(ping_sample(static_cast<std::uint64_t>(i)));
  };
  Subscription<wire::LoopSample> pong(t, pong_topic(), [run, send, warmup, pings](const wire::LoopSample& s) {
    const int i = run->next.load();
    if (run->done || s.seq != static_cast<std::uint64_t>(i)) return;
    if (i >= warmup) run->rtt.push_back(std::chrono::duration<double, std::micro>(Clock::now() - run->sent_at).count());
    if (i + 1 == warmup + pings) {
      run->done = true;
      return;
    }
    run->next = i + 1;
    send(i + 1);
  });
  if (!ping.wait_for_readers(1, 20s) || !pong.wait_for_writers(1, 20s)) return {};
  std::this_thread::sleep_for(1500ms);  // cross-vendor discovery settles after the first match
  send(0);
  int last = -1;
  const auto give_up = Clock::now() + 60s;
  while (!run->done && Clock::now() < give_up) {
    std::this_thread::sleep_for(200ms);
    const int now = run->next.load();
    if (now == last && !run->done) send(now);
    last = now;
  }
  if (!run->done) {
    std::fprintf(stderr, "ping-pong gave up after 60 s at ping %d\n", run->next.load());
    run->done = true;
    return {};
  }
  std::vector<double> rtt = run->rtt;
  std::sort(rtt.begin(), rtt.end());
  if (rtt.empty()) return {};
  return {rtt[rtt.size() / 2], rtt[std::min(rtt.size() - 1, rtt.size() * 99 / 100)], rtt.back(), rtt.size()};
}

}  // namespace sintonia::transport::bench
