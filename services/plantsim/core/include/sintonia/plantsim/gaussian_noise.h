// A seeded, platform-independent source of standard normal samples for sensor noise.
#pragma once

#include <cstdint>

namespace sintonia::plantsim {

// Standard normal N(0, 1) samples from xoshiro256** (state seeded through splitmix64) and the
// Box–Muller transform. Unlike std::normal_distribution, the sequence is specified here and is
// the same with every standard library, so a seed reproduces a recorded experiment anywhere.
// No allocation; next() never throws.
class GaussianNoise {
 public:
  explicit GaussianNoise(std::uint64_t seed = 1) { reseed(seed); }

  // Restarts the sequence: after reseed(s) the samples are those of GaussianNoise(s).
  void reseed(std::uint64_t seed);

  // The next N(0, 1) sample.
  double next();

  // The next uniform sample in (0, 1) (never 0, never 1).
  double next_uniform();

 private:
  std::uint64_t next_u64();

  std::uint64_t s_[4]{};
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace sintonia::plantsim
