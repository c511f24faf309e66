#pragma once
// The clocks the shells read, in nanoseconds. Not for the pure cores, which take time as an argument.
#include <cstdint>

namespace sintonia::text {

// The wall clock (system_clock) since the Unix epoch, for stamps on the wire.
std::int64_t wall_ns();
// The monotonic clock (steady_clock, CLOCK_MONOTONIC), for timeouts, leases and rate limits.
std::int64_t mono_ns();

}  // namespace sintonia::text
