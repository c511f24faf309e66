#include "sintonia/fleet/fleet_file.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "sintonia/text/text.h"

namespace sintonia::fleet {
namespace {

using text::trim;

std::vector<std::string> split_words(const std::string& s) {
  std::vector<std::string> out;
  std::istringstream in(s);
  std::string w;
  while (in >> w) out.push_back(w);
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

std::string Section::title() const {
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

ConfigError Section::error(const std::string& key, const std::string& problem) const {
  const Entry* e = find(key);
  return ConfigError(file_ + ":" + std::to_string(e ? e->line : line_) + ": " + title() + " " + key + ": " +
                     problem);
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
  if (v != std::floor(v) || v < static_cast<double>(lo) || v > static_cast<double>(hi)) {
    throw error(key, "must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "] (got " +
                         text(key) + ")");
  }
  return static_cast<long long>(v);
}

std::vector<double> Section::numbers(const std::string& key) const {
  std::vector<double> out;
  for (const auto& w : split_words(text(key))) {
    double v = 0.0;
    if (!parse_double(w, &v)) throw error(key, "must be finite numbers separated by spaces (got \"" + w + "\")");
    out.push_back(v);
  }
  return out;
}

std::vector<std::string> Section::words(const std::string& key) const { return split_words(text(key)); }

void Section::reject_unused() const {
  for (const auto& e : entries_) {
    if (!used_.count(e.key)) throw error(e.key, "unknown key in a " + type_ + " section");
  }
}

std::vector<const Section*> FleetFile::of_type(const std::string& type) const {
  std::vector<const Section*> out;
  for (const auto& s : sections) {
    if (s.type() == type) out.push_back(&s);
  }
  return out;
}

FleetFile parse_fleet_text(const std::string& text, const std::string& path) {
  FleetFile f;
  f.path = path;
  std::istringstream in(text);
  std::string raw;
  int n = 0;
  while (std::getline(in, raw)) {
    ++n;
    const std::string line = trim(raw.substr(0, raw.find('#')));
    if (line.empty()) continue;
    const std::string where = path + ":" + std::to_string(n) + ": ";
    if (line.front() == '[') {
      if (line.back() != ']') throw ConfigError(where + "a section header must end with ']'");
      auto words = split_words(line.substr(1, line.size() - 2));
      if (words.size() < 2) throw ConfigError(where + "a section header needs a type and an id, e.g. [plant quad-1]");
      std::string type = words.front();
      words.erase(words.begin());
      f.sections.emplace_back(path, n, std::move(type), std::move(words));
      continue;
    }
    const auto eq = line.find('=');
    if (eq == std::string::npos) throw ConfigError(where + "expected 'key = value' or '[type id]' (got \"" + line + "\")");
    if (f.sections.empty()) throw ConfigError(where + "a setting before the first [section]");
    Entry e{trim(line.substr(0, eq)), trim(line.substr(eq + 1)), n};
    if (e.key.empty()) throw ConfigError(where + "empty key");
    if (f.sections.back().has(e.key)) {
      throw ConfigError(where + f.sections.back().title() + " " + e.key + ": given twice");
    }
    f.sections.back().add(std::move(e));
  }
  return f;
}

FleetFile read_fleet_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path + ": cannot read the configuration file");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_fleet_text(text.str(), path);
}

}  // namespace sintonia::fleet
