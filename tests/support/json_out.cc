#include "json_out.h"

#include <limits>
#include <sstream>

namespace sintonia::testing {
namespace {

const Json* find_key(const Json& j, const std::string& key) {
  if (j.is_object()) {
    for (const auto& [k, v] : j.items()) {
      if (k == key) return &v;
      if (const Json* inner = find_key(v, key)) return inner;
    }
  } else if (j.is_array()) {
    for (const auto& v : j) {
      if (const Json* inner = find_key(v, key)) return inner;
    }
  }
  return nullptr;
}

}  // namespace

Json document(const std::string& text) {
  Json whole = Json::parse(text, nullptr, false);
  if (!whole.is_discarded()) return whole;
  Json found = Json::value_t::discarded;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || (line.front() != '{' && line.front() != '[')) continue;
    Json j = Json::parse(line, nullptr, false);
    if (!j.is_discarded()) found = std::move(j);
  }
  return found;
}

Json at(const Json& j, const std::string& key) {
  const Json* v = find_key(j, key);
  return v != nullptr ? *v : Json();
}

double number_at(const Json& j, const std::string& key) {
  const Json v = at(j, key);
  return v.is_number() ? v.get<double>() : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace sintonia::testing
