#pragma once
// A quadcopter roll cascade of three hosted loops with its flight mode, transport-free: the
// daemon's half of issue 4's flight-mode switches. The switching itself is QuadRollSwitch
// (cascade.h), the same code the pure QuadRollCascade runs; this adds the hand-over of a mode
// requested on the command side to the loop thread, at a sample boundary.
//
// Threads: request_mode() and live() from any thread; step() from the loop's thread only.
#include <atomic>
#include <cstdint>

#include "sintonia/controller/cascade.h"
#include "sintonia/controller/loop_host.h"

namespace sintonia::controller {

// True when `mode` runs the level at `depth` of the roll cascade (0 rate, 1 angle, 2 velocity):
// each mode runs the levels up to its own.
constexpr bool mode_runs(FlightMode mode, int depth) noexcept { return depth <= static_cast<int>(mode); }

class QuadRollHost {
 public:
  // The levels are borrowed (the controller node owns them) and must outlive this object.
  QuadRollHost(LoopHost& rate, LoopHost& angle, LoopHost& velocity, FlightMode initial) noexcept
      : rate_(rate), angle_(angle), velocity_(velocity), requested_(static_cast<std::uint8_t>(initial)),
        live_(pack(initial, -1)) {}

  // ---- command side
  // The mode the next step() runs (a later request before that step supersedes it).
  void request_mode(FlightMode mode) noexcept { requested_.store(static_cast<std::uint8_t>(mode), std::memory_order_release); }
  FlightMode requested_mode() const noexcept { return static_cast<FlightMode>(requested_.load(std::memory_order_acquire)); }
  // The mode the loop runs and the sample (step()'s `k`) from which it runs it; since_step = −1
  // before the first step.
  struct LiveMode {
    FlightMode mode = FlightMode::kPosition;
    std::int64_t since_step = -1;
  };
  LiveMode live() const noexcept { return unpack(live_.load(std::memory_order_acquire)); }

  // ---- loop side
  // Sample k (the caller's index, e.g. the plant step; increasing): takes the requested mode at
  // this sample boundary, then QuadRollSwitch::step over the three LoopHosts (each drains its own
  // gain and experiment mailboxes). Never throws, never allocates.
  QuadRollStep step(std::int64_t k, double pilot_command, const QuadRollMeasurements& y) noexcept;

  LoopHost& rate() noexcept { return rate_; }
  LoopHost& angle() noexcept { return angle_; }
  LoopHost& velocity() noexcept { return velocity_; }

 private:
  // Mode and step in one word, so live() never sees the mode of one switch with the step of another.
  static std::int64_t pack(FlightMode m, std::int64_t step) noexcept { return (step + 1) * 4 + static_cast<std::int64_t>(m); }
  static LiveMode unpack(std::int64_t v) noexcept { return {static_cast<FlightMode>(v % 4), v / 4 - 1}; }

  LoopHost& rate_;
  LoopHost& angle_;
  LoopHost& velocity_;
  QuadRollSwitch switch_;
  std::atomic<std::uint8_t> requested_;
  std::atomic<std::int64_t> live_;
};

}  // namespace sintonia::controller
