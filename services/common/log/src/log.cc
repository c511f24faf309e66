#include "sintonia/log/log.h"

#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <mutex>

#include "sintonia/text/wall_clock.h"

namespace sintonia::log {

RateLimiter::RateLimiter(int burst, std::int64_t interval_ns, std::size_t max_texts)
    : burst_(burst), interval_ns_(interval_ns), max_texts_(max_texts) {}

RateLimiter::Verdict RateLimiter::admit(const std::string& text, std::int64_t now_ns) {
  auto it = windows_.find(text);
  if (it == windows_.end()) {
    if (windows_.size() >= max_texts_) {
      std::erase_if(windows_, [&](const auto& w) { return now_ns - w.second.start_ns >= interval_ns_; });
      if (windows_.size() >= max_texts_) windows_.clear();  // all active: forget rather than grow
    }
    it = windows_.emplace(text, Window{now_ns, 0, 0}).first;
  }
  Window& w = it->second;
  if (now_ns - w.start_ns >= interval_ns_) {
    w.start_ns = now_ns;
    w.count = 0;
  }
  if (w.count >= burst_) {
    ++w.dropped;
    return {false, 0};
  }
  ++w.count;
  const Verdict v{true, w.dropped};
  w.dropped = 0;
  return v;
}

std::string format_line(Level level, std::string_view text, std::uint64_t dropped_before, bool journal) {
  std::string out;
  if (journal) out = "<" + std::to_string(static_cast<int>(level)) + ">";
  out += text;
  if (dropped_before > 0) out += " (" + std::to_string(dropped_before) + " identical lines dropped before this one)";
  out += '\n';
  return out;
}

bool names_stream(const char* journal_stream, std::uint64_t dev, std::uint64_t ino) {
  if (journal_stream == nullptr) return false;
  unsigned long long d = 0, i = 0;
  char rest = 0;
  return std::sscanf(journal_stream, "%llu:%llu%c", &d, &i, &rest) == 2 && d == dev && i == ino;
}

namespace {

bool stderr_is_journal() {
  struct stat st {};
  return fstat(STDERR_FILENO, &st) == 0 &&
         names_stream(std::getenv("JOURNAL_STREAM"), static_cast<std::uint64_t>(st.st_dev),
                      static_cast<std::uint64_t>(st.st_ino));
}

struct Sink {
  std::mutex mu;
  const bool journal = stderr_is_journal();
  Level level = Level::kInfo;
  RateLimiter limiter{5, 10'000'000'000};  // 5 identical lines per 10 s
};

Sink& sink() {
  static Sink s;
  return s;
}

}  // namespace

void set_level(Level level) {
  Sink& s = sink();
  const std::lock_guard lock(s.mu);
  s.level = level;
}

void write(Level level, std::string_view line) {
  Sink& s = sink();
  const auto now = text::mono_ns();
  const std::lock_guard lock(s.mu);
  if (static_cast<int>(level) > static_cast<int>(s.level)) return;
  const auto v = s.limiter.admit(std::string(line), now);
  if (!v.emit) return;
  const std::string bytes = format_line(level, line, v.dropped_before, s.journal);
  std::fwrite(bytes.data(), 1, bytes.size(), stderr);  // stderr is unbuffered: one write per line
}

void error(std::string_view line) { write(Level::kError, line); }
void warning(std::string_view line) { write(Level::kWarning, line); }
void info(std::string_view line) { write(Level::kInfo, line); }
void debug(std::string_view line) { write(Level::kDebug, line); }

}  // namespace sintonia::log
