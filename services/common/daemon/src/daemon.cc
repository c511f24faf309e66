#include "sintonia/daemon/daemon.h"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "sintonia/cli_args/cli_args.h"

namespace sintonia::daemon {
namespace {
std::atomic<bool> g_stop{false};
}  // namespace

void install_stop_signals() {
  signal(SIGINT, [](int) { g_stop = true; });
  signal(SIGTERM, [](int) { g_stop = true; });
}

bool stop_requested() { return g_stop; }

Heartbeat::Heartbeat(transport::Transport& transport, const std::string& service_id, const std::string& kind,
                     const std::string& vendor)
    : writer_(transport, transport::topics::heartbeats()) {
  sample_.service_id = service_id;
  sample_.service_kind = kind;
  sample_.vendor = vendor;
  sample_.started_ns = text::wall_ns();
}

CpuLatencyRequest::CpuLatencyRequest(std::int32_t microseconds, const std::string& device) {
  if (microseconds < 0)
    throw std::runtime_error("cpu latency must be >= 0 us (got " + std::to_string(microseconds) + ")");
  fd_ = ::open(device.c_str(), O_WRONLY | O_CLOEXEC);
  if (fd_ < 0) throw std::runtime_error("cannot open " + device + ": " + std::strerror(errno));
  // The device takes the bound as a binary 32-bit integer; it holds while the file is open.
  if (::write(fd_, &microseconds, sizeof microseconds) != static_cast<ssize_t>(sizeof microseconds)) {
    const std::string why = std::strerror(errno);
    ::close(fd_);
    throw std::runtime_error("cannot write the latency bound to " + device + ": " + why);
  }
}

CpuLatencyRequest::~CpuLatencyRequest() { ::close(fd_); }

std::int32_t parse_cpu_latency_us(const std::string& text) {
  const auto v = cli_args::finite(text);
  if (!v || *v < 0 || *v > 1e6 || *v != std::floor(*v))
    throw std::invalid_argument("--cpu-latency-us must be a whole number of microseconds 0..1000000 (got \"" + text +
                                "\")");
  return static_cast<std::int32_t>(*v);
}

void add_cpu_latency_flag(CLI::App& app, std::optional<CpuLatencyRequest>& request) {
  app.add_option_function<std::string>(
         "--cpu-latency-us", [&request](const std::string& v) { request.emplace(parse_cpu_latency_us(v)); },
         "hold every CPU's wake-up latency at most US (PM QoS, needs root); 0 makes\n"
         "idle CPUs poll, for the fastest lockstep loops (BENCHMARKS.md)")
      ->type_name("US");
}

}  // namespace sintonia::daemon
