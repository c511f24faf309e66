#pragma once
// JSON text for the tools' and reports' machine output, defined once: string literals and numbers.
#include <string>
#include <string_view>

namespace sintonia::json {

// `s` as a JSON string literal: quotes, backslashes and control characters escaped (UTF-8 kept).
std::string quote(std::string_view s);
// The shortest text that reads back as exactly `v` (std::to_chars); null when not finite, since
// JSON has no NaN or infinity.
std::string number(double v);

}  // namespace sintonia::json
