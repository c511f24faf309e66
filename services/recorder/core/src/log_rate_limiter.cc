#include "sintonia/recorder/log_rate_limiter.h"

#include <algorithm>
#include <stdexcept>

namespace sintonia::recorder {

LogRateLimiter::LogRateLimiter(std::int64_t period_ns, std::size_t max_messages)
    : period_ns_(period_ns), max_messages_(max_messages) {
  if (period_ns <= 0) throw std::invalid_argument("period_ns must be > 0 (got " + std::to_string(period_ns) + ")");
  if (max_messages == 0) throw std::invalid_argument("max_messages must be >= 1 (got 0)");
}

std::string LogRateLimiter::line(const std::string& message, std::uint64_t count) {
  if (count <= 1) return message;
  return message + " (repeated " + std::to_string(count) + " times)";
}

std::vector<std::string> LogRateLimiter::admit(const std::string& message, std::int64_t now_ns) {
  std::vector<std::string> out;
  auto it = entries_.find(message);
  if (it == entries_.end()) {
    if (entries_.size() >= max_messages_) {
      const auto oldest = std::min_element(entries_.begin(), entries_.end(), [](const auto& a, const auto& b) {
        return a.second.logged_ns < b.second.logged_ns;
      });
      if (oldest->second.held > 0) out.push_back(line(oldest->first, oldest->second.held));
      entries_.erase(oldest);
    }
    entries_.emplace(message, Entry{now_ns, 0});
    out.push_back(message);
    return out;
  }
  Entry& e = it->second;
  if (now_ns - e.logged_ns < period_ns_) {
    ++e.held;
    return out;
  }
  out.push_back(line(message, e.held + 1));
  e = Entry{now_ns, 0};
  return out;
}

std::vector<std::string> LogRateLimiter::flush(std::int64_t now_ns) {
  std::vector<std::string> out;
  for (auto it = entries_.begin(); it != entries_.end();) {
    Entry& e = it->second;
    if (now_ns - e.logged_ns < period_ns_) {
      ++it;
    } else if (e.held > 0) {
      out.push_back(line(it->first, e.held));
      e = Entry{now_ns, 0};
      ++it;
    } else {
      it = entries_.erase(it);
    }
  }
  return out;
}

}  // namespace sintonia::recorder
