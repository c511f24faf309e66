// Lockstep clock: the plant advances in simulated time, one sample per actuation received.
#pragma once

#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "sintonia/plantsim/plant.h"

namespace sintonia::plantsim {

// What on_actuation() did with an actuation.
enum class ActuationStatus {
  kAdvanced,    // tagged with the awaited step k: applied, the plant is at k+1, y(k+1) published
  kDuplicate,   // tagged k−1: the actuation just applied arrived again; ignored
  kStale,       // tagged < k−1: older than the last one applied; ignored
  kFuture,      // tagged > k: answers a sample that was never published; ignored
  kWrongSize,   // u has not num_inputs() elements; ignored
  kNonFinite,   // u holds NaN or ±inf; ignored (the plant would never recover from it)
  kNotStarted,  // start() was not called yet; ignored
  kFinished,    // the step limit was reached; ignored
};

struct LockstepCounters {
  std::int64_t advanced = 0;
  std::int64_t duplicate = 0;
  std::int64_t stale = 0;
  std::int64_t future = 0;
  std::int64_t wrong_size = 0;
  std::int64_t non_finite = 0;
  std::int64_t not_started = 0;
  std::int64_t finished = 0;
};

// Deterministic lockstep: y(k) is published tagged k; step k+1 happens only when the actuation
// tagged k arrives. Anything else is ignored, counted and reported by its status, so the sequence
// of plant states depends only on the sequence of accepted actuations, never on timing.
// Not thread-safe: the node serialises calls. No allocation after construction; never throws
// after construction.
class LockstepStepper {
 public:
  // Receives each published sample: its step k, its simulated time k·Ts in ns (rounded) and y(k)
  // (valid only during the call).
  using Publish =
      std::function<void(std::int64_t step, std::int64_t stamp_ns, std::span<const double> y)>;

  // The plant is not owned and must outlive the stepper. step_limit < 0: no limit; otherwise the
  // stepper stops after publishing y(step_limit) (actuations are then kFinished).
  // Throws std::invalid_argument naming "publish" if publish is empty.
  LockstepStepper(Plant& plant, Publish publish, std::int64_t step_limit = -1);

  // Resets the plant to its initial state, the step to 0 and the counters, and publishes y(0).
  void start();
  // See ActuationStatus. On kAdvanced the publish callback has run before this returns.
  ActuationStatus on_actuation(std::int64_t step, std::span<const double> u);
  // Publishes y(k) again (e.g. when the node's timeout suspects the sample was lost). Does
  // nothing before start().
  void republish();

  bool started() const { return started_; }
  // The step whose actuation is awaited (the step of the last published sample).
  std::int64_t step() const { return step_; }
  bool finished() const { return step_limit_ >= 0 && step_ >= step_limit_; }
  std::span<const double> last_outputs() const { return y_; }
  const LockstepCounters& counters() const { return counters_; }
  const Plant& plant() const { return plant_; }

 private:
  void publish_current();

  Plant& plant_;
  Publish publish_;
  std::int64_t step_limit_;
  std::vector<double> y_;
  bool started_ = false;
  std::int64_t step_ = 0;
  LockstepCounters counters_;
};

}  // namespace sintonia::plantsim
