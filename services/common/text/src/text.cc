#include "sintonia/text/text.h"

#include <charconv>
#include <cstdio>

namespace sintonia::text {

std::string trim(std::string_view s) {
  constexpr std::string_view kSpace = " \t\r\n\v\f";
  const auto b = s.find_first_not_of(kSpace);
  if (b == std::string_view::npos) return "";
  return std::string(s.substr(b, s.find_last_not_of(kSpace) - b + 1));
}

std::string num(double v, int significant) {
  char buf[48];
  const auto res = significant > 0 ? std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, significant)
                                   : std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

std::string hex(std::uint64_t v) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

}  // namespace sintonia::text
