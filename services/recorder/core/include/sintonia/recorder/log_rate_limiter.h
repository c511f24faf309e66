// Rate limiting of repeated identical log lines (a full disk refuses every batch of a loop: one
// line per batch would flood the log). Pure: the caller passes the time in.
//
// Per distinct message: the first occurrence is logged at once. Identical ones within period_ns of
// the last line logged for it are held back and counted. The next occurrence after the period is
// logged as "MESSAGE (repeated N times)", N being the occurrences that line stands for (those held
// back plus itself), and flush() reports held-back occurrences of a message that stopped coming.
// So every occurrence is in exactly one line's count (the first line counts 1), and a message
// takes at most one line per period.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace sintonia::recorder {

class LogRateLimiter {
 public:
  /// period_ns > 0 and max_messages >= 1 (std::invalid_argument naming the parameter otherwise).
  /// At most max_messages distinct messages are tracked; a new one past that makes the limiter
  /// forget the message logged longest ago, reporting its held-back count first (see admit()).
  explicit LogRateLimiter(std::int64_t period_ns, std::size_t max_messages = 256);

  /// Accounts one occurrence of `message` at now_ns. Returns the lines to log now (usually none
  /// or one: a second when tracking `message` forgets another message with held-back repeats).
  std::vector<std::string> admit(const std::string& message, std::int64_t now_ns);
  /// Lines for messages with held-back repeats whose period has passed; forgets the messages
  /// quiet for a whole period. Call it periodically (the recorder's tick).
  std::vector<std::string> flush(std::int64_t now_ns);

 private:
  struct Entry {
    std::int64_t logged_ns = 0;  // when its last line was logged
    std::uint64_t held = 0;      // occurrences since then, not yet in a line
  };
  static std::string line(const std::string& message, std::uint64_t count);

  std::int64_t period_ns_;
  std::size_t max_messages_;
  std::map<std::string, Entry> entries_;
};

}  // namespace sintonia::recorder
