#pragma once
// The fleet configuration file both daemons read (deploy/fleet/*.conf). Format, one setting a line:
//
//   # comment (also after a value: "ts_s = 0.01  # seconds")
//   [plant quad-1]              a section: its type and one or more ids
//   kind = quadcopter           key = value; a value may hold several words, space-separated
//
// Section types: `plant <asset>` (read by plantsim), `asset <asset>` and `loop <asset> <loop>`
// (read by the controller); each daemon ignores the others' sections. Every key of a section a
// daemon reads must be used by it: an unknown key is an error naming the file, line and key.
#include <cstddef>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace sintonia::fleet {

// A configuration error; what() is one line "FILE:LINE: [section] key: problem".
class ConfigError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

struct Entry {
  std::string key;
  std::string value;  // trimmed, comment removed
  int line = 0;
};

class Section {
 public:
  Section(std::string file, int line, std::string type, std::vector<std::string> ids)
      : file_(std::move(file)), line_(line), type_(std::move(type)), ids_(std::move(ids)) {}

  const std::string& type() const { return type_; }
  const std::vector<std::string>& ids() const { return ids_; }
  const std::vector<Entry>& entries() const { return entries_; }
  // "[plant quad-1]"
  std::string title() const;
  bool has(const std::string& key) const;
  // The value of `key` (marked used). Throws ConfigError naming the key when it is absent.
  const std::string& text(const std::string& key) const;
  std::string text_or(const std::string& key, const std::string& fallback) const;
  // A finite number; throws ConfigError naming the key when it does not parse.
  double number(const std::string& key) const;
  double number_or(const std::string& key, double fallback) const;
  // An integer in [lo, hi].
  long long integer_or(const std::string& key, long long fallback, long long lo, long long hi) const;
  std::vector<double> numbers(const std::string& key) const;        // space-separated
  std::vector<std::string> words(const std::string& key) const;     // space-separated
  // Throws ConfigError for the first key never read through the accessors above.
  void reject_unused() const;
  // Builds the error message "FILE:LINE: [type ids] key: problem" (line of the key, or of the
  // section header when the key is absent).
  ConfigError error(const std::string& key, const std::string& problem) const;

  void add(Entry e) { entries_.push_back(std::move(e)); }
  void mark_used(const std::string& key) const { used_.insert(key); }

 private:
  const Entry* find(const std::string& key) const;
  std::string file_;
  int line_;
  std::string type_;
  std::vector<std::string> ids_;
  std::vector<Entry> entries_;
  mutable std::set<std::string> used_;
};

struct FleetFile {
  std::string path;
  std::vector<Section> sections;
  // The sections of one type, in file order.
  std::vector<const Section*> of_type(const std::string& type) const;
};

// Reads and tokenises the file. Throws ConfigError naming the file (unreadable) or the line
// (a line that is neither a section header, a key = value, blank nor a comment; a key given twice
// in one section; an entry before the first section; a section header without an id).
FleetFile read_fleet_file(const std::string& path);
// The same from text (for tests); `path` names it in errors.
FleetFile parse_fleet_text(const std::string& text, const std::string& path);

}  // namespace sintonia::fleet
