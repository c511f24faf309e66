#include "sintonia/daemon/systemd_notify.h"

#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <iostream>

namespace sintonia::daemon {

bool notify(const std::string& state) {
  const char* path = std::getenv("NOTIFY_SOCKET");
  if (path == nullptr || path[0] == '\0') return false;
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  const std::size_t n = std::strlen(path);
  if (n >= sizeof addr.sun_path || (path[0] != '/' && path[0] != '@')) return false;
  std::memcpy(addr.sun_path, path, n);
  if (path[0] == '@') addr.sun_path[0] = '\0';  // abstract namespace
  const int fd = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return false;
  const auto len = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + n);
  const bool sent = ::sendto(fd, state.data(), state.size(), MSG_NOSIGNAL, reinterpret_cast<const sockaddr*>(&addr), len) ==
                    static_cast<ssize_t>(state.size());
  ::close(fd);
  return sent;
}

void ready(const std::string& line) {
  std::cout << line << std::endl;
  notify("READY=1\nSTATUS=" + line);
}

Watchdog::Watchdog() {
  const char* usec = std::getenv("WATCHDOG_USEC");
  const char* pid = std::getenv("WATCHDOG_PID");
  if (usec == nullptr) return;
  if (pid != nullptr && std::strtoll(pid, nullptr, 10) != static_cast<long long>(::getpid())) return;
  const long long us = std::strtoll(usec, nullptr, 10);
  if (us <= 0) return;
  period_ = std::chrono::microseconds(us / 2);
  next_ = std::chrono::steady_clock::now();
}

void Watchdog::tick() {
  if (!enabled()) return;
  const auto now = std::chrono::steady_clock::now();
  if (now < next_) return;
  notify("WATCHDOG=1");
  next_ = now + period_;
}

}  // namespace sintonia::daemon
