#pragma once
// The one way the project writes and reads JSON: nlohmann-json, with keys in insertion order so a
// document reads in the order it is built. Non-finite numbers are written as null.
#include <nlohmann/json.hpp>
#include <string>

namespace sintonia::json {

using Json = nlohmann::ordered_json;

// `j` as text: compact on one line (indent < 0) or indented. Invalid UTF-8 in a string (names
// come from the wire) is replaced by U+FFFD rather than thrown on.
std::string dump(const Json& j, int indent = -1);

}  // namespace sintonia::json
