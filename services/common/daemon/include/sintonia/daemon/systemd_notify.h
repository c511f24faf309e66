#pragma once
// The systemd service protocol (sd_notify(3)) without libsystemd: a daemon started by a
// Type=notify unit tells systemd when it is ready and, with WatchdogSec=, that it is alive. Outside
// systemd (no NOTIFY_SOCKET in the environment) every call does nothing.
#include <chrono>
#include <string>

namespace sintonia::daemon {

// Sends `state` (e.g. "READY=1\nSTATUS=...") to $NOTIFY_SOCKET (a path, or "@name" for the
// abstract namespace). Whether it was sent; false without NOTIFY_SOCKET or on a socket error.
bool notify(const std::string& state);

// Prints the daemon's READY line on stdout (tests and scripts wait for it) and tells systemd the
// same (READY=1, STATUS=the line).
void ready(const std::string& line);

// WATCHDOG=1 at half the period systemd asks for ($WATCHDOG_USEC, for this process: $WATCHDOG_PID),
// from the loop that proves the daemon alive: call tick() from it often. Without a watchdog,
// tick() does nothing.
class Watchdog {
 public:
  Watchdog();
  void tick();
  bool enabled() const { return period_.count() > 0; }

 private:
  std::chrono::microseconds period_{0};
  std::chrono::steady_clock::time_point next_;
};

}  // namespace sintonia::daemon
