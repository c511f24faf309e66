#pragma once
// The project's one reader of `key = value` configuration files (the fleet file, the design spec
// of `sintonia design`, the file of `sintonia tune --spec`). Format, one setting a line:
//
//   # comment (also after a value: "ts_s = 0.01  # seconds")
//   [plant quad-1]              a section: its type and one or more ids (Format::sections)
//   kind = quadcopter           key = value; both trimmed; a value may hold several words
//
// Every error is one line "FILE:LINE: [type ids] key: problem" (no "[...]" in a file without
// sections; LINE is the key's, or the section header's when the key is absent; an entry set from
// the command line names its origin, e.g. "--set", in place of FILE:LINE).
#include <set>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace sintonia::config {

// A configuration error. where() is "FILE:LINE" (or "FILE", or an origin such as "--set"), key()
// the key it is about ("" for errors about a line or the file), problem() the rest.
class ConfigError : public std::invalid_argument {
 public:
  // what() == message, about the file as a whole ("f.conf: cannot read the configuration file").
  explicit ConfigError(const std::string& message) : std::invalid_argument(message) {}
  // what() == "where: [section] key: problem" (section "" for none).
  ConfigError(std::string where, const std::string& section, std::string key, std::string problem);
  const std::string& where() const { return where_; }
  const std::string& key() const { return key_; }
  const std::string& problem() const { return problem_; }

 private:
  std::string where_, key_, problem_;
};

struct Entry {
  std::string key;
  std::string value;  // trimmed, comment removed
  std::string file;   // the file, or the origin of a setting not from a file ("--set")
  int line = 0;       // 0: not from a file
  // "f.conf:4", or `file` alone when line == 0.
  std::string where() const;
};

class Section {
 public:
  Section(std::string file, int line, std::string type, std::vector<std::string> ids)
      : file_(std::move(file)), line_(line), type_(std::move(type)), ids_(std::move(ids)) {}

  const std::string& type() const { return type_; }
  const std::vector<std::string>& ids() const { return ids_; }
  // In file order; a repeatable key (Format::repeatable) once per line.
  const std::vector<Entry>& entries() const { return entries_; }
  // "[plant quad-1]"; "" for the one section of a file without sections.
  std::string title() const;
  bool has(const std::string& key) const;
  // The value of `key` (marked used). Throws ConfigError "is required" when it is absent.
  const std::string& text(const std::string& key) const;
  std::string text_or(const std::string& key, const std::string& fallback) const;
  // A finite number (strtod, the whole value); throws ConfigError
  // "must be a finite number (got \"v\")".
  double number(const std::string& key) const;
  double number_or(const std::string& key, double fallback) const;
  // An integer in [lo, hi] (written as a number: "1e3" is 1000); throws ConfigError
  // "must be an integer in [lo, hi] (got v)".
  long long integer_or(const std::string& key, long long fallback, long long lo, long long hi) const;
  // true/1/yes or false/0/no; throws ConfigError "must be true or false (got \"v\")".
  bool boolean_or(const std::string& key, bool fallback) const;
  // Finite numbers separated by spaces or commas (none for an empty value); throws ConfigError
  // "must be finite numbers separated by spaces or commas (got \"w\")".
  std::vector<double> numbers(const std::string& key) const;
  // Words separated by spaces.
  std::vector<std::string> words(const std::string& key) const;
  // Throws ConfigError "unknown key in a <type> section" ("unknown key" without sections) for the
  // first entry never read through the accessors above.
  void reject_unused() const;
  // Where `key` is set: its entry's where(), or the section header's line ("FILE" alone for the
  // section of a file without sections) when the key is absent.
  std::string where(const std::string& key) const;
  // The error "where(key): [type ids] key: problem".
  ConfigError error(const std::string& key, const std::string& problem) const;

  // Appends an entry (the reader; a repeated key is the reader's to refuse).
  void add(Entry e) { entries_.push_back(std::move(e)); }
  // Replaces the entry of e.key (its first, if repeated), or appends it: a setting from the
  // command line over the file's.
  void set(Entry e);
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

// How a file is laid out.
struct Format {
  // true: every setting belongs to a "[type id ...]" section (a header needs a type and an id; a
  // setting before the first header is an error). false: no headers; the file is one section of
  // type "" without ids.
  bool sections = true;
  // Keys that may be given more than once in a section (each line is its own entry); any other key
  // given twice is an error.
  std::set<std::string> repeatable;
};

struct ConfigFile {
  std::string path;
  std::vector<Section> sections;  // without Format::sections, exactly one
  // The sections of one type, in file order.
  std::vector<const Section*> of_type(const std::string& type) const;
};

// Reads and tokenises a file. Throws ConfigError naming the file (unreadable: "PATH: cannot read
// the configuration file") or the line: a line that is neither a section header, key = value,
// blank nor a comment ("expected 'key = value' or '[type id]' (got \"...\")", without sections
// "expected 'key = value' (got \"...\")"); an empty key; a key given twice in one section
// ("[s] k: given twice"); a setting before the first section; a section header without an id.
ConfigFile read_config_file(const std::string& path, const Format& format);
// The same from text; `path` names it in errors.
ConfigFile parse_config_text(const std::string& text, const std::string& path, const Format& format);

}  // namespace sintonia::config
