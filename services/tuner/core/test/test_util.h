#pragma once
// Shared helpers for the VRFT tests: seeded excitation and noise-free plant data.
#include <cstdint>
#include <random>
#include <vector>

#include "sintonia/signal/filter.h"
#include "sintonia/vrft/vrft.h"

namespace sintonia::vrft::testing {

/// Piecewise-constant random input (levels in [-1, 1] held for `hold` samples), fixed seed.
inline std::vector<double> random_steps(std::size_t n, std::uint32_t seed, std::size_t hold = 5) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> d(-1.0, 1.0);
  std::vector<double> u(n);
  double level = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    if (k % hold == 0) level = d(gen);
    u[k] = level;
  }
  return u;
}

inline Experiment lti_experiment(const signal::TransferFunction& g, std::vector<double> u) {
  Experiment e;
  e.y = signal::filter(g, u);
  e.u = std::move(u);
  return e;
}

}  // namespace sintonia::vrft::testing
