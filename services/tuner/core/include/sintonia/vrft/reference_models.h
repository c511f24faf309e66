#pragma once
// Reference-model designers (docs/methods.md §2, §4 and §6). All models in positive powers of z.
#include <optional>

#include "sintonia/signal/transfer_function.h"

namespace sintonia::vrft {

using signal::TransferFunction;

/// Annex A (quadcopter thesis, eq. 36): upper bound of the percent overshoot of the step response of
///   T(z) = (1-p)^2/(1-z1) (z - z1)/(z - p)^2,  z1 = p + k (1 - p),  0 < p < 1, 0 < k < 1,
/// from y[n+1] = 1 + (k-p)/(1-k) p^n + k(1-p)/(1-k) n p^n evaluated at the real stationary point n*.
/// Returns 0 when the response has no interior maximum (n* <= 0). Throws std::invalid_argument
/// naming "p" or "k" when out of (0, 1).
double annex_a_overshoot_percent(double k, double p);
/// The k in (0, 1) whose Annex A overshoot equals overshoot_percent (bisection to 1e-14).
/// Throws std::invalid_argument naming "overshoot_percent" if it is not reachable in (0, 1).
double annex_a_k_for_overshoot(double p, double overshoot_percent);

/// Quadcopter reference models (quadcopter §3.2, eq. 8-12).
struct QuadcopterModels {
  double p_m;    // e^(-T/T_m)
  double a1;     // (1 + p_m)/2, rate loop
  double a2;     // (5 + p_m)/6, angle loop
  double z_p3;   // a2^(1/5), velocity loop double pole
  double k3;     // Annex A k for the overshoot target
  double z_z3;   // z_p3 + k3 (1 - z_p3)
  double t3_gain;  // (1 - z_p3)^2 / (1 - z_z3)
  TransferFunction t1d_shape;  // (1-a1)^2/(z-a1)^2  (T1d = k1 * shape; flexible VRFT)
  TransferFunction t2d_shape;  // (1-a2)^2/(z-a2)^2
  TransferFunction t3d;        // t3_gain (z - z_z3)/(z - z_p3)^2, unit static gain
};
/// Throws std::invalid_argument naming "t_m_s", "ts_s" (> 0) or "overshoot_percent" (in (0, 100)).
QuadcopterModels quadcopter_reference_models(double t_m_s, double ts_s, double overshoot_percent = 5.0);

/// UPS resonant reference model (UPS eq. 28-35, with eq. 33 corrected to
/// z0 = sin(theta_z0 - theta_z)/sin(pi - theta_z0)):
///   Td(z) = k z (z - z0)^2 / (z - p0)^4, unit gain and zero phase at f0_hz.
struct UpsReferenceModel {
  double z0;
  double k;
  TransferFunction td;
};
/// Throws std::invalid_argument naming "p0" (in (0, 1)), "f0_hz" (0 < f0 < fs/2) or "fs_hz" (> 0).
UpsReferenceModel ups_reference_model(double p0, double f0_hz = 60.0, double fs_hz = 21600.0);

/// Inductor-current model (UPS §3.4): T_diL = [C_f f_s (z - 1)/z + Y0] Td (capacitor current by the
/// backward difference, plus the load current). Throws std::invalid_argument naming "c_f_f",
/// "fs_hz" (> 0) or "y0_s" (>= 0).
TransferFunction ups_current_model(const TransferFunction& td, double c_f_f = 300e-6, double fs_hz = 21600.0,
                                   double y0_s = 0.0);

/// T_diL exactly as the UPS thesis prints it (§3.4): [C_f (z - 1)/z + Y0] Td, i.e. WITHOUT the f_s
/// of the backward difference. With Y0 = 0.2 S only this form reproduces the thesis's K_iL numbers
/// from our plant (K_iL(0.60) = 3.946 against 3.955), so the UPS recipe uses it (why in
/// services/tuner/README.md); ups_current_model() is the physical one.
TransferFunction ups_current_model_as_printed(const TransferFunction& td, double c_f_f = 300e-6, double y0_s = 0.2);

/// Generic second-order model with unit static gain: continuous poles with
/// zeta = -ln(OS)/sqrt(pi^2 + ln^2 OS) (zeta = 1 for OS = 0) and omega_n = 4/(zeta t_s) (2 % settling),
/// mapped by z = e^(s ts_s); optional zero at zero_z (|zero_z| < 1 recommended), and delay_samples
/// extra poles at the origin. Throws std::invalid_argument naming "settling_time_s", "overshoot",
/// "ts_s" or "zero_z" (== 1).
TransferFunction second_order_model(double settling_time_s, double overshoot, double ts_s,
                                    std::optional<double> zero_z = std::nullopt, int delay_samples = 0);

}  // namespace sintonia::vrft
