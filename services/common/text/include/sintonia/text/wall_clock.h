#pragma once
// The wall clock (system_clock) in nanoseconds since the Unix epoch, for stamps on the wire.
// Not for the pure cores, which take time as an argument.
#include <cstdint>

namespace sintonia::text {

std::int64_t wall_ns();

}  // namespace sintonia::text
