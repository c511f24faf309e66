#pragma once
// The daemons' diagnostics: one line per call on stderr, thread-safe, with the sd-daemon(3) priority
// prefix ("<3>" error, "<4>" warning, "<6>" info, "<7>" debug) when stderr is the systemd journal
// (JOURNAL_STREAM names it), so journald files each line under its priority; a terminal or a test
// sees the bare line. Identical lines beyond a burst are dropped per interval, and the next one let
// through says how many were. User-facing CLI output (tables, --json, usage) is not logging.
#include <cstdint>
#include <string>
#include <string_view>
#include <unordered_map>

namespace sintonia::log {

enum class Level { kError = 3, kWarning = 4, kInfo = 6, kDebug = 7 };

void error(std::string_view line);
void warning(std::string_view line);
void info(std::string_view line);
void debug(std::string_view line);
void write(Level level, std::string_view line);
// Lines less severe than `level` are dropped (default kInfo: debug lines are).
void set_level(Level level);

// ---- the pure core, for tests ----

// Admits at most `burst` lines of the same text per `interval_ns` (a window opened by the first of
// them); the rest are counted. The first line admitted after dropped ones carries their count.
// Remembers at most `max_texts` texts: past that, texts whose window has ended are forgotten.
class RateLimiter {
 public:
  RateLimiter(int burst, std::int64_t interval_ns, std::size_t max_texts = 1024);
  struct Verdict {
    bool emit = false;
    std::uint64_t dropped_before = 0;  // same-text lines dropped since the last one emitted
  };
  Verdict admit(const std::string& text, std::int64_t now_ns);

 private:
  struct Window {
    std::int64_t start_ns = 0;
    int count = 0;
    std::uint64_t dropped = 0;
  };
  int burst_;
  std::int64_t interval_ns_;
  std::size_t max_texts_;
  std::unordered_map<std::string, Window> windows_;
};

// The bytes written for one line: the priority prefix when `journal`, the text, the count of dropped
// repeats when there are any, and a newline.
std::string format_line(Level level, std::string_view text, std::uint64_t dropped_before, bool journal);
// Whether JOURNAL_STREAM's value ("DEVICE:INODE", sd_journal_stream_fd(3)) names the file `dev`/`ino`.
bool names_stream(const char* journal_stream, std::uint64_t dev, std::uint64_t ino);

}  // namespace sintonia::log
