#include "sintonia/json/json.h"

namespace sintonia::json {

std::string dump(const Json& j, int indent) { return j.dump(indent, ' ', false, Json::error_handler_t::replace); }

}  // namespace sintonia::json
