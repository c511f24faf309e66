// Half-bridge UPS inverter with its output LC filter and a resistive load (average model).
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Dense>

#include "sintonia/plantsim/gaussian_noise.h"
#include "sintonia/plantsim/plant.h"
#include "sintonia/plantsim/profiles.h"

namespace sintonia::plantsim {

// Averaged half-bridge (UPS thesis §2): the bridge applies u_sat = clamp(u_v, −vcc_v/2, +vcc_v/2)
// to the filter (the PWM average over one switching period; switching ripple is not modelled).
//   l_f_h · di_L/dt = u_sat − r_l_ohm·i_L − v_C
//   c_f_f · dv_C/dt = i_L − Y(k)·v_C − i_dist
// Y(k): the load admittance in S from a LoadStepSchedule (0 = no load, 0.2 S = 5 Ω), constant
// over each sample; i_dist: a disturbance current drawn from the output node, in A.
// Discretisation: exact ZOH at fs_hz (one matrix exponential per distinct load admittance, at
// construction), so the sampled state equals the continuous solution to rounding.
// Inputs {u_v, i_dist_a}; outputs {v_out_v, i_l_a} (plus optional seeded sensor noise).
class UpsInverter final : public Plant {
 public:
  struct Params {
    double l_f_h = 1e-3;       // filter inductance L_f
    double c_f_f = 300e-6;     // filter capacitance C_f
    double r_l_ohm = 0.0;      // inductor series resistance (0 in the thesis)
    double vcc_v = 520.0;      // DC bus: the bridge voltage is limited to ±vcc_v/2
    double fs_hz = 21600.0;    // sampling (= PWM) frequency
    LoadStepSchedule load{0.0};  // the load admittance over the samples
    double noise_v_out_v = 0.0;  // sensor noise standard deviations (>= 0)
    double noise_i_l_a = 0.0;
    std::uint64_t noise_seed = 1;
    double v0_v = 0.0;         // initial capacitor voltage
    double i0_a = 0.0;         // initial inductor current

    // Throws std::invalid_argument naming the field and its allowed range: l_f_h, c_f_f, vcc_v,
    // fs_hz > 0 and finite; r_l_ohm, noise_* >= 0; v0_v, i0_a finite. (The schedule validated
    // itself when it was built.)
    void validate() const;
  };

  UpsInverter();  // the default Params
  // Validates p (throws std::invalid_argument as Params::validate()).
  explicit UpsInverter(const Params& p);

  std::size_t num_inputs() const override { return 2; }
  std::size_t num_outputs() const override { return 2; }
  double ts_s() const override { return 1.0 / p_.fs_hz; }
  const std::vector<std::string>& input_names() const override;
  const std::vector<std::string>& output_names() const override;
  void outputs(std::span<double> y) const override;
  void advance(std::span<const double> u) override;
  void reset() override;

  const Params& params() const { return p_; }
  std::int64_t sample_index() const { return k_; }
  // Number of advance() calls whose u_v exceeded the bus limits ±vcc_v/2 since reset().
  std::int64_t clipped_count() const { return clipped_; }
  // The bridge voltage actually applied by the last advance(), V.
  double last_bridge_v() const { return last_bridge_v_; }
  // The load admittance in force over the current sample, S.
  double load_admittance_s() const { return p_.load.admittance_at(k_); }
  // The true state [i_L, v_C].
  const Eigen::Vector2d& state() const { return x_; }
  // The LC resonance 1/(2π√(L_f C_f)), Hz.
  double resonance_hz() const;
  // The exact discretisation for load admittance y_s (computed on the fly: not real-time).
  static std::pair<Eigen::Matrix2d, Eigen::Matrix2d> discretize(const Params& p, double y_s);

 private:
  void measure();

  struct Model {
    double admittance_s;
    Eigen::Matrix2d ad;
    Eigen::Matrix2d bd;
  };

  Params p_;
  std::vector<Model> models_;  // one per distinct admittance of the schedule
  Eigen::Vector2d x_;
  double y_[2]{};
  double last_bridge_v_ = 0.0;
  std::int64_t k_ = 0;
  std::int64_t clipped_ = 0;
  GaussianNoise noise_;
};

}  // namespace sintonia::plantsim
