// Test helper process for recorder_kill_test: one loop's sample stream at 2 kHz, as a plant's
// controller would publish it. usage: sample_loop DOMAIN PARTITION
// Once a reader matched, publishes quad-1/rate batches of 10 samples every 5 ms, seqs from 0,
// stamps 1700000000 s + seq ms, whether a recorder is up or not; prints "PUBLISHING" when it
// starts. On SIGTERM it prints "PUBLISHED <n>" (samples written) and leaves with _exit(0), without
// tearing DDS down: Fast DDS 2.9 can hang deleting a writer whose readers were killed (its
// heartbeat thread holds the writer's lock in add_gaps_for_holes_in_history_), which is what
// the recorder's kill -9 does to this one.
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <thread>

#include "sintonia/transport/topics.h"
#include "sintonia/transport/typed.h"

namespace {

std::atomic<bool> stop{false};
void on_term(int) { stop = true; }

constexpr std::int64_t kStart = 1'700'000'000'000'000'000;
constexpr std::size_t kBatch = 10;

sintonia::wire::SampleBatch batch(std::uint64_t first) {
  sintonia::wire::SampleBatch b;
  b.asset_id = "quad-1";
  b.loop_id = "rate";
  b.first_seq = first;
  b.first_step = static_cast<std::int64_t>(first);
  b.first_stamp_ns = kStart + static_cast<std::int64_t>(first) * 1'000'000;
  b.ts_s = 0.001;
  b.gain_version = 1;
  for (std::size_t i = 0; i < kBatch; ++i) {
    const double k = static_cast<double>(first + i);
    b.reference.push_back(std::sin(0.01 * k));
    b.measurement.push_back(0.9 * std::sin(0.01 * k - 0.1));
    b.control.push_back(0.04 * std::cos(0.01 * k));
  }
  return b;
}

}  // namespace

int main(int argc, char** argv) {
  namespace st = sintonia::transport;
  using namespace std::chrono_literals;
  if (argc != 3) {
    std::fprintf(stderr, "usage: sample_loop DOMAIN PARTITION\n");
    return 2;
  }
  ::signal(SIGTERM, on_term);
  st::Config c;
  c.backend = st::parse_backend("fast");
  c.domain_id = std::stoi(argv[1]);
  c.partition = argv[2];
  c.identity = "test";
  c.insecure = true;
  auto t = st::make_transport(c);
  st::Writer<sintonia::wire::SampleBatch> samples(*t, st::topics::loop_samples());
  if (!samples.wait_for_readers(1, 20s)) {
    std::fprintf(stderr, "sample_loop: no reader in 20 s\n");
    _exit(2);
  }
  std::this_thread::sleep_for(1s);  // matching settles after the first match
  std::printf("PUBLISHING\n");
  std::fflush(stdout);
  std::uint64_t published = 0;
  auto next = std::chrono::steady_clock::now();
  while (!stop) {
    samples.write(batch(published));
    published += kBatch;
    next += 5ms;
    std::this_thread::sleep_until(next);
  }
  std::printf("PUBLISHED %llu\n", static_cast<unsigned long long>(published));
  std::fflush(stdout);
  _exit(0);
}
