#pragma once
// What the daemons' mains share besides run() (run.h): the stop signals, the PM QoS request of
// --cpu-latency-us and the once-a-second heartbeat.
#include <chrono>
#include <cstdint>
#include <optional>
#include <string>

#include "sintonia/text/wall_clock.h"
#include "sintonia/transport/topics.h"

namespace CLI {
class App;
}

namespace sintonia::daemon {

// SIGINT and SIGTERM set stop_requested().
void install_stop_signals();
bool stop_requested();

// Asks the kernel (PM QoS) to keep every CPU's wake-up latency at most `microseconds` while this
// object lives; the kernel drops the request when the file closes, so a killed process leaves
// nothing behind. With 0 an idle CPU polls instead of halting: on a VM whose idle vCPUs halt at
// once, a lockstep loop's step then no longer pays a halted vCPU's wake-up (BENCHMARKS.md).
// Throws std::runtime_error naming the device and the system error (it is root-only).
// parse_cpu_latency_us reads the flag --cpu-latency-us: a whole number 0..1000000, else
// std::invalid_argument naming the flag.
class CpuLatencyRequest {
 public:
  explicit CpuLatencyRequest(std::int32_t microseconds, const std::string& device = "/dev/cpu_dma_latency");
  ~CpuLatencyRequest();
  CpuLatencyRequest(const CpuLatencyRequest&) = delete;
  CpuLatencyRequest& operator=(const CpuLatencyRequest&) = delete;

 private:
  int fd_ = -1;
};

std::int32_t parse_cpu_latency_us(const std::string& text);
// Declares --cpu-latency-us US on `app`: given, it makes `request` (which must outlive the parse).
void add_cpu_latency_flag(CLI::App& app, std::optional<CpuLatencyRequest>& request);

// The service's Heartbeat sample, published by tick() once a second.
class Heartbeat {
 public:
  Heartbeat(transport::Transport& transport, const std::string& service_id, const std::string& kind,
            const std::string& vendor);
  // Call often; when a second has passed, publishes with the counters `collect()` returns.
  template <class Collect>
  void tick(Collect collect) {
    const auto now = std::chrono::steady_clock::now();
    if (now < next_) return;
    sample_.counters = collect();
    sample_.stamp_ns = text::wall_ns();
    writer_.write(sample_);
    ++sample_.seq;
    next_ += std::chrono::seconds(1);
  }

 private:
  transport::Writer<wire::Heartbeat> writer_;
  wire::Heartbeat sample_;
  std::chrono::steady_clock::time_point next_ = std::chrono::steady_clock::now();
};

}  // namespace sintonia::daemon
