#pragma once
// Small text helpers shared by every service, defined once (pure std: the cores use them too).
#include <cstdint>
#include <string>
#include <string_view>

namespace sintonia::text {

// `s` without leading and trailing whitespace (space, tab, CR, LF, VT, FF).
std::string trim(std::string_view s);
// `v` as text: with significant == 0, the shortest text that reads back as exactly `v` ("0.5",
// "0.30000000000000004", "1e-05", "nan", "-inf"); else rounded to that many significant digits as
// printf's %g does (num(3.6e6, 6) == "3.6e+06", what an ostream prints by default).
std::string num(double v, int significant = 0);
// `v` as 16 lower-case hex digits, zero-padded (the gain-set hash as every tool prints it).
std::string hex(std::uint64_t v);

}  // namespace sintonia::text
