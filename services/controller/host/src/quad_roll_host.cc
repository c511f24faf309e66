#include "sintonia/controller/quad_roll_host.h"

namespace sintonia::controller {

QuadRollStep QuadRollHost::step(std::int64_t k, double pilot, const QuadRollMeasurements& y) noexcept {
  const FlightMode mode = requested_mode();
  const bool first = !switch_.started();
  const QuadRollStep s = switch_.step(rate_, angle_, velocity_, mode, pilot, y);
  if (first || live().mode != mode) live_.store(pack(mode, k), std::memory_order_release);
  return s;
}

}  // namespace sintonia::controller
