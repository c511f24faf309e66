// The sampled-data plant interface shared by every plant simulator of plantsim.
#pragma once

#include <cstddef>
#include <span>
#include <string>
#include <vector>

namespace sintonia::plantsim {

// A sampled-data plant: a continuous (or exactly discretised) system driven through a zero-order
// hold. Sample k is the instant t = k·ts_s(); the inputs given to advance() are held over
// [k·ts_s, (k+1)·ts_s) and the state is integrated to sample k+1.
//
// Real-time contract: outputs() and advance() do not allocate and do not throw. Their span
// arguments must have exactly num_outputs() / num_inputs() elements; a wrong size is a programming
// error and aborts (the callers in this library check sizes before calling). Non-finite inputs are
// not filtered here: they propagate into the state (LockstepStepper rejects them before they reach
// the plant).
class Plant {
 public:
  virtual ~Plant() = default;
  virtual std::size_t num_inputs() const = 0;
  virtual std::size_t num_outputs() const = 0;
  // Sampling period in seconds, > 0.
  virtual double ts_s() const = 0;
  virtual const std::vector<std::string>& input_names() const = 0;
  virtual const std::vector<std::string>& output_names() const = 0;
  // y(k): the measured outputs of the current state (after sensor noise and the measurement filter
  // when configured). Calling it repeatedly between two advance() calls returns the same values.
  virtual void outputs(std::span<double> y) const = 0;
  // Holds u over one sample [kTs, (k+1)Ts) and integrates the state to k+1. No allocation.
  virtual void advance(std::span<const double> u) = 0;
  // Back to the initial state, sample index 0, and the initial noise seed: a reset plant repeats
  // exactly the same output sequence for the same inputs.
  virtual void reset() = 0;
};

}  // namespace sintonia::plantsim
