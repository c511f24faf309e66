#include "sintonia/daemon/daemon.h"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace sintonia::daemon {
namespace {
std::atomic<bool> g_stop{false};
}  // namespace

void install_stop_signals() {
  signal(SIGINT, [](int) { g_stop = true; });
  signal(SIGTERM, [](int) { g_stop = true; });
}

bool stop_requested() { return g_stop; }

std::optional<std::map<std::string, std::string>> parse_flags(const std::vector<std::string>& args,
                                                              const std::vector<std::string>& known) {
  if (std::find(args.begin(), args.end(), "--help") != args.end() ||
      std::find(args.begin(), args.end(), "-h") != args.end()) {
    return std::nullopt;
  }
  std::map<std::string, std::string> values;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a.rfind("--", 0) != 0) throw std::invalid_argument("unexpected argument \"" + a + "\"");
    if (std::find(known.begin(), known.end(), a) == known.end()) throw std::invalid_argument("unknown flag " + a);
    if (i + 1 >= args.size()) throw std::invalid_argument(a + " needs a value");
    values[a] = args[++i];
  }
  return values;
}

double parse_number(const std::string& flag, const std::string& text) {
  std::size_t used = 0;
  double d = 0;
  try {
    d = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text.size() || !std::isfinite(d)) {
    throw std::invalid_argument(flag + " must be a number (got \"" + text + "\")");
  }
  return d;
}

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
  const double v = parse_number("--cpu-latency-us", text);
  if (v < 0 || v > 1e6 || v != std::floor(v))
    throw std::invalid_argument("--cpu-latency-us must be a whole number of microseconds 0..1000000 (got \"" + text +
                                "\")");
  return static_cast<std::int32_t>(v);
}

}  // namespace sintonia::daemon
