// The linear parameter-varying plant of the LPV thesis (§4.1): ÿ + p·ẏ + y = u.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "sintonia/plantsim/gaussian_noise.h"
#include "sintonia/plantsim/plant.h"
#include "sintonia/plantsim/profiles.h"

namespace sintonia::plantsim {

// ÿ + p(t)·ẏ + y = u, state [y, ẏ], with a measured scheduling parameter p.
// Two ways to drive p:
//   - input (default): p is the second input, held with u over the sample (ZOH); the "p" output
//     at sample k is the p applied over the previous sample (p0 before the first advance()).
//   - profile (Params::p_profile set): p(t) is the given SinusoidProfile evaluated continuously
//     inside the sample by the integrator; the "p" input is ignored; the "p" output at sample k
//     is p(k·Ts).
// Integration: classical RK4 with `substeps` fixed substeps per sample (default 40, h = 5 ms).
// Measured max |y error| over 1000 samples of a ±1 square wave with p sinusoidal and held, against
// the exact ZOH solution (matrix exponential): 1.1e-7 (5 substeps), 6.7e-9 (10), 4.2e-10 (20),
// 2.6e-11 (40), 1.6e-12 (80): the O(h⁴) of RK4. Profile mode against 2000 substeps: the same.
// (lpv_plant_test.cc, RungeKuttaMatchesExactZohForHeldP.)
// Inputs {u, p}; outputs {y, p}; y plus optional seeded white Gaussian noise (noise_y, for the
// instrumental-variable experiments of methods §1; the p output is noise-free).
class LpvPlant final : public Plant {
 public:
  struct Params {
    double ts_s = 0.2;
    int substeps = 40;           // RK4 substeps per sample, >= 1
    double p0 = 1.0;             // the "p" output before the first advance() (input mode)
    double y0 = 0.0;             // initial y
    double ydot0 = 0.0;          // initial ẏ
    double noise_y = 0.0;        // standard deviation of the noise on the y output, >= 0
    std::uint64_t noise_seed = 1;
    std::optional<SinusoidProfile> p_profile;  // set: p(t) comes from it, not from the input

    // Throws std::invalid_argument naming the field: ts_s > 0 ("ts_s"); substeps in [1, 100000]
    // ("substeps"); p0, y0, ydot0 finite; noise_y >= 0; p_profile's ts_s equal to ts_s
    // ("p_profile.ts_s").
    void validate() const;
  };

  LpvPlant();  // the default Params
  // Validates p (throws std::invalid_argument as Params::validate()).
  explicit LpvPlant(const Params& p);

  std::size_t num_inputs() const override { return 2; }
  std::size_t num_outputs() const override { return 2; }
  double ts_s() const override { return p_.ts_s; }
  const std::vector<std::string>& input_names() const override;
  const std::vector<std::string>& output_names() const override;
  void outputs(std::span<double> y) const override;
  void advance(std::span<const double> u) override;
  void reset() override;

  const Params& params() const { return p_; }
  std::int64_t sample_index() const { return k_; }
  // The true state [y, ẏ].
  const Eigen::Vector2d& state() const { return x_; }

 private:
  Params p_;
  Eigen::Vector2d x_;
  double y_out_ = 0.0;
  double p_out_ = 0.0;
  GaussianNoise noise_;
  std::int64_t k_ = 0;
};

}  // namespace sintonia::plantsim
