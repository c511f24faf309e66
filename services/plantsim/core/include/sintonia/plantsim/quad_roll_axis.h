// Roll axis of a quadcopter (pitch by symmetry): propulsion lag, inertia, lateral drag.
#pragma once

#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "sintonia/plantsim/gaussian_noise.h"
#include "sintonia/plantsim/plant.h"
#include "sintonia/plantsim/profiles.h"
#include "sintonia/signal/filter.h"

namespace sintonia::plantsim {

// Continuous dynamics (quadcopter thesis, eq. 4 plus a first-order propulsion lag):
//   τ' = (u_sat − τ)/t_m_s                 τ: normalised roll torque actually produced
//   ω' = b_rad_s2 · τ                      ω = φ': roll rate, rad/s
//   φ' = ω                                 φ: roll angle, rad
//   v' = g_m_s2 · φ − k_drag_per_m · (v − w) v: lateral velocity, m/s; w: wind velocity, m/s
// u_sat = clamp(u, u_min, u_max) (the actuator limits). The wind enters through the drag on the
// airspeed v − w; w(t) = wind_const_m_s + a 1 − cos gust + first-order Gauss–Markov turbulence,
// sampled at k·Ts and held over the sample like u.
// Discretisation: exact ZOH of the linear system in (u_sat, w) (one matrix exponential at
// construction), so the sampled response equals the analytic one to rounding.
// Inputs {u}; outputs {rate_rad_s, angle_rad, velocity_m_s}: the state at sample k plus seeded
// white Gaussian sensor noise of the given standard deviations (0 = noise-free), then, when
// filter_cutoff_hz > 0, each channel through a 2nd-order Butterworth low-pass (bilinear with
// pre-warping, sintonia::signal::butterworth2_lowpass: unit DC gain, −3 dB at the cutoff). The
// thesis filters the gyro and accelerometer signals at 10 Hz (experimental set-up); the filters start in the
// steady state of the initial (noise-free) outputs, so a plant at rest shows no start transient.
class QuadRollAxis final : public Plant {
 public:
  struct Params {
    double ts_s = 0.0041;          // sampling period (the thesis's 244 Hz loop)
    double t_m_s = 0.0136;         // propulsion time constant T_m
    double b_rad_s2 = 176.0;       // roll acceleration per unit command
    // Linear drag over mass, 1/s: the velocity pole e^{−k·Ts} = 0.9990 of the thesis's identified
    // G3 = 0.04420/(z − 0.9990); the numerator here is g(1 − e^{−k·Ts})/k = 0.04020 (9 % lower:
    // the thesis fitted simulator data, this is the bare linear model).
    double k_drag_per_m = 0.244;
    double g_m_s2 = 9.81;          // gravity
    // Actuator limits on the normalised command; the defaults (±inf) disable them.
    double u_min = -std::numeric_limits<double>::infinity();
    double u_max = std::numeric_limits<double>::infinity();
    // Sensor noise standard deviations (>= 0).
    double noise_rate_rad_s = 0.0;
    double noise_angle_rad = 0.0;
    double noise_velocity_m_s = 0.0;
    std::uint64_t noise_seed = 1;  // seeds the sensor noise and the turbulence (separate streams)
    // Wind.
    double wind_const_m_s = 0.0;
    double gust_amplitude_m_s = 0.0;  // 0 disables the gust
    double gust_start_s = 0.0;
    double gust_duration_s = 1.0;
    double turbulence_std_m_s = 0.0;  // stationary standard deviation; 0 disables turbulence
    double turbulence_tau_s = 1.0;    // correlation time of the turbulence
    // Measurement filter cutoff, Hz: 0 disables it, otherwise 0 < f < 1/(2·ts_s) (thesis: 10).
    double filter_cutoff_hz = 0.0;
    // Initial state.
    double rate0_rad_s = 0.0;
    double angle0_rad = 0.0;
    double velocity0_m_s = 0.0;

    // Throws std::invalid_argument naming the field and its allowed range: ts_s, t_m_s,
    // b_rad_s2, g_m_s2, gust_duration_s, turbulence_tau_s > 0; k_drag_per_m, noise_*,
    // turbulence_std_m_s, gust_start_s >= 0; u_min < u_max (not NaN); filter_cutoff_hz 0 or in
    // (0, 1/(2·ts_s)); other fields finite.
    void validate() const;
  };

  QuadRollAxis();  // the default Params
  // Validates p (throws std::invalid_argument as Params::validate()) and discretises.
  explicit QuadRollAxis(const Params& p);

  std::size_t num_inputs() const override { return 1; }
  std::size_t num_outputs() const override { return 3; }
  double ts_s() const override { return p_.ts_s; }
  const std::vector<std::string>& input_names() const override;
  const std::vector<std::string>& output_names() const override;
  void outputs(std::span<double> y) const override;
  void advance(std::span<const double> u) override;
  void reset() override;

  const Params& params() const { return p_; }
  std::int64_t sample_index() const { return k_; }
  // Number of advance() calls whose command was clipped by the actuator limits since reset().
  std::int64_t clipped_count() const { return clipped_; }
  // The wind velocity held over the current sample [k·Ts, (k+1)·Ts), m/s.
  double wind_m_s() const;
  // The true (noise-free) state [τ, ω, φ, v].
  const Eigen::Vector4d& state() const { return x_; }
  // The discretised model x(k+1) = ad x(k) + bd [u_sat; w].
  const Eigen::Matrix4d& ad() const { return ad_; }
  const Eigen::Matrix<double, 4, 2>& bd() const { return bd_; }

 private:
  void measure();

  Params p_;
  Eigen::Matrix4d ad_;
  Eigen::Matrix<double, 4, 2> bd_;
  OneMinusCosineGust gust_;
  double turbulence_a_ = 0.0;  // e^{−Ts/τ_turb}
  double turbulence_b_ = 0.0;  // σ·√(1 − a²)

  Eigen::Vector4d x_;
  double turbulence_m_s_ = 0.0;
  double y_[3]{};
  std::int64_t k_ = 0;
  std::int64_t clipped_ = 0;
  GaussianNoise sensor_noise_;
  GaussianNoise turbulence_noise_;
  std::vector<signal::Filter> filters_;  // empty, or one per output
};

}  // namespace sintonia::plantsim
