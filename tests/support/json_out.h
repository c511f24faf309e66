#pragma once
// The commands' and reports' JSON read back in tests, with the library that writes it.
#include <string>

#include "sintonia/json/json.h"

namespace sintonia::testing {

using json::Json;

// `text` as one JSON document (a report.json) or, when it is not one, the last of its lines that is
// (a command prints its --json result on one line after its progress lines). A discarded value
// (is_discarded()) when there is none.
Json document(const std::string& text);
// The first value named `key` in `j`, depth-first in document order (what the first "key": in the
// text holds); null when there is none.
Json at(const Json& j, const std::string& key);
// at() as a number; NaN when absent or not a number (null).
double number_at(const Json& j, const std::string& key);

}  // namespace sintonia::testing
