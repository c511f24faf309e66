#include "sintonia/config/config_file.h"

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "sintonia/text/text.h"

namespace sintonia::config {
namespace {

using text::trim;

std::vector<std::string> split_words(const std::string& s, bool commas) {
  std::vector<std::string> out;
  std::string w;
  for (const char c : s) {
    if (std::isspace(static_cast<unsigned char>(c)) || (commas && c == ',')) {
      if (!w.empty()) out.push_back(w);
      w.clear();
    } else {
      w += c;
    }
  }
  if (!w.empty()) out.push_back(w);
  return out;
}

bool parse_double(const std::string& w, double* out) {
  if (w.empty()) return false;
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(w.c_str(), &end);
  if (errno != 0 || end != w.c_str() + w.size() || !std::isfinite(v)) return false;
  *out = v;
  return true;
}

}  // namespace

ConfigError::ConfigError(std::string where, const std::string& section, std::string key, std::string problem)
    : std::invalid_argument(where + ": " + (section.empty() ? "" : section + " ") + key + ": " + problem),
      where_(std::move(where)),
      key_(std::move(key)),
      problem_(std::move(problem)) {}

std::string Entry::where() const { return line > 0 ? file + ":" + std::to_string(line) : file; }

std::string Section::title() const {
  if (type_.empty()) return "";
  std::string t = "[" + type_;
  for (const auto& id : ids_) t += " " + id;
  return t + "]";
}

const Entry* Section::find(const std::string& key) const {
  for (const auto& e : entries_) {
    if (e.key == key) return &e;
  }
  return nullptr;
}

bool Section::has(const std::string& key) const { return find(key) != nullptr; }

void Section::set(Entry e) {
  for (auto& old : entries_) {
    if (old.key == e.key) {
      old = std::move(e);
      return;
    }
  }
  entries_.push_back(std::move(e));
}

std::string Section::where(const std::string& key) const {
  const Entry* e = find(key);
  if (e) return e->where();
  return line_ > 0 ? file_ + ":" + std::to_string(line_) : file_;
}

ConfigError Section::error(const std::string& key, const std::string& problem) const {
  return ConfigError(where(key), title(), key, problem);
}

const std::string& Section::text(const std::string& key) const {
  const Entry* e = find(key);
  if (!e) throw error(key, "is required");
  used_.insert(key);
  return e->value;
}

std::string Section::text_or(const std::string& key, const std::string& fallback) const {
  return has(key) ? text(key) : fallback;
}

double Section::number(const std::string& key) const {
  double v = 0.0;
  if (!parse_double(text(key), &v)) throw error(key, "must be a finite number (got \"" + text(key) + "\")");
  return v;
}

double Section::number_or(const std::string& key, double fallback) const {
  return has(key) ? number(key) : fallback;
}

long long Section::integer_or(const std::string& key, long long fallback, long long lo, long long hi) const {
  if (!has(key)) return fallback;
  const double v = number(key);
  // Checked before the cast: a double beyond long long's range is undefined behaviour.
  if (v != std::floor(v) || v < static_cast<double>(lo) || v > static_cast<double>(hi)) {
    throw error(key, "must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "] (got " +
                         text(key) + ")");
  }
  return static_cast<long long>(v);
}

bool Section::boolean_or(const std::string& key, bool fallback) const {
  if (!has(key)) return fallback;
  const std::string& v = text(key);
  if (v == "true" || v == "1" || v == "yes") return true;
  if (v == "false" || v == "0" || v == "no") return false;
  throw error(key, "must be true or false (got \"" + v + "\")");
}

std::vector<double> Section::numbers(const std::string& key) const {
  std::vector<double> out;
  for (const auto& w : split_words(text(key), true)) {
    double v = 0.0;
    if (!parse_double(w, &v)) {
      throw error(key, "must be finite numbers separated by spaces or commas (got \"" + w + "\")");
    }
    out.push_back(v);
  }
  return out;
}

std::vector<std::string> Section::words(const std::string& key) const { return split_words(text(key), false); }

void Section::reject_unused() const {
  for (const auto& e : entries_) {
    if (!used_.count(e.key)) throw error(e.key, type_.empty() ? "unknown key" : "unknown key in a " + type_ + " section");
  }
}

std::vector<const Section*> ConfigFile::of_type(const std::string& type) const {
  std::vector<const Section*> out;
  for (const auto& s : sections) {
    if (s.type() == type) out.push_back(&s);
  }
  return out;
}

ConfigFile parse_config_text(const std::string& text, const std::string& path, const Format& format) {
  ConfigFile f;
  f.path = path;
  if (!format.sections) f.sections.emplace_back(path, 0, "", std::vector<std::string>{});
  std::istringstream in(text);
  std::string raw;
  int n = 0;
  while (std::getline(in, raw)) {
    ++n;
    const std::string line = trim(raw.substr(0, raw.find('#')));
    if (line.empty()) continue;
    const std::string where = path + ":" + std::to_string(n);
    if (format.sections && line.front() == '[') {
      if (line.back() != ']') throw ConfigError(where + ": a section header must end with ']'");
      auto words = split_words(line.substr(1, line.size() - 2), false);
      if (words.size() < 2) {
        throw ConfigError(where + ": a section header needs a type and an id, e.g. [plant quad-1]");
      }
      std::string type = words.front();
      words.erase(words.begin());
      f.sections.emplace_back(path, n, std::move(type), std::move(words));
      continue;
    }
    const auto eq = line.find('=');
    if (eq == std::string::npos) {
      throw ConfigError(where + ": expected 'key = value'" + (format.sections ? " or '[type id]'" : "") + " (got \"" +
                        line + "\")");
    }
    if (f.sections.empty()) throw ConfigError(where + ": a setting before the first [section]");
    Section& s = f.sections.back();
    Entry e{trim(line.substr(0, eq)), trim(line.substr(eq + 1)), path, n};
    if (e.key.empty()) throw ConfigError(where + ": empty key");
    if (s.has(e.key) && !format.repeatable.count(e.key)) throw ConfigError(where, s.title(), e.key, "given twice");
    s.add(std::move(e));
  }
  return f;
}

ConfigFile read_config_file(const std::string& path, const Format& format) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path + ": cannot read the configuration file");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_config_text(text.str(), path, format);
}

}  // namespace sintonia::config
