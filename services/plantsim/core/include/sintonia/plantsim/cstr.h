// The continuous stirred-tank reactor of the LPV thesis (§4.2), in normalised units.
#pragma once

#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "sintonia/plantsim/gaussian_noise.h"
#include "sintonia/plantsim/plant.h"

namespace sintonia::plantsim {

// ẋ₁ = −2x₁² + (1 − x₁)·u_sat,  ẋ₂ = x₁² − x₂·u_sat,  y = x₂,  u_sat = clamp(u, u_min, u_max).
// u is the normalised flow through the tank (physically >= 0: a negative flow drives x₁ below 0,
// where −2x₁² escapes to −∞ in finite time, hence u_min = 0 by default). For a constant u > 0 the
// equilibrium is x₁ = (−u + √(u² + 8u))/4, x₂ = x₁²/u: y goes from 0.5 (u → 0) to 0 (u → ∞);
// u = 1 gives x₁ = 0.5, y = 0.25, the default initial state.
// Integration: classical RK4 with `substeps` fixed substeps per sample (default 40, h = 2.5 ms).
// Measured max |y error| over 3600 samples of u steps every 6 s (0.12 … 4), against 2000
// substeps: 2.1e-7 (5 substeps), 1.3e-8 (10), 7.7e-10 (20), 4.7e-11 (40), 2.9e-12 (80).
// (cstr_test.cc, RungeKuttaMatchesFineReference.)
// Inputs {u}; outputs {y}: x₂ plus optional seeded white Gaussian noise (noise_y).
class Cstr final : public Plant {
 public:
  struct Params {
    double ts_s = 0.1;
    int substeps = 40;  // RK4 substeps per sample, >= 1
    double x1_0 = 0.5;  // initial state: the equilibrium for u = 1
    double x2_0 = 0.25;
    double u_min = 0.0;
    double u_max = std::numeric_limits<double>::infinity();
    double noise_y = 0.0;  // standard deviation of the noise on y, >= 0
    std::uint64_t noise_seed = 1;

    // Throws std::invalid_argument naming the field: ts_s > 0; substeps in [1, 100000];
    // x1_0, x2_0 finite; noise_y >= 0; u_min < u_max, u_min >= 0 (a negative flow has no physical meaning
    // and makes the model escape to infinity).
    void validate() const;
  };

  Cstr();  // the default Params
  // Validates p (throws std::invalid_argument as Params::validate()).
  explicit Cstr(const Params& p);

  // The equilibrium [x₁, x₂] for a constant u > 0 (throws std::invalid_argument "u must be
  // finite and > 0" otherwise).
  static Eigen::Vector2d equilibrium(double u);
  // The constant input whose equilibrium output is y: from x₁ = 1 − 2y, u = (1 − 2y)²/y. Throws
  // std::invalid_argument "y must be in (0, 0.5)" otherwise (no input reaches it).
  static double equilibrium_input(double y);

  std::size_t num_inputs() const override { return 1; }
  std::size_t num_outputs() const override { return 1; }
  double ts_s() const override { return p_.ts_s; }
  const std::vector<std::string>& input_names() const override;
  const std::vector<std::string>& output_names() const override;
  void outputs(std::span<double> y) const override;
  void advance(std::span<const double> u) override;
  void reset() override;

  const Params& params() const { return p_; }
  std::int64_t sample_index() const { return k_; }
  std::int64_t clipped_count() const { return clipped_; }
  // The true state [x₁, x₂].
  const Eigen::Vector2d& state() const { return x_; }

 private:
  Params p_;
  Eigen::Vector2d x_;
  double y_out_ = 0.0;
  GaussianNoise noise_;
  std::int64_t k_ = 0;
  std::int64_t clipped_ = 0;
};

}  // namespace sintonia::plantsim
