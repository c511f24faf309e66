// UPS (UPS thesis §4.2): K_iL by feedback-path VRFT from the open-loop multi-sine trial, then the
// resonant voltage controller by standard VRFT from a second trial with the current loop closed,
// on the plantsim LC inverter loaded with 5 ohm (Y0 = 0.2 S).
#include <cmath>
#include <iostream>
#include <numbers>
#include <vector>

#include <gtest/gtest.h>

#include "sintonia/control/controller.h"
#include "sintonia/plantsim/ups_inverter.h"
#include "sintonia/vrft/closed_loop.h"
#include "sintonia/vrft/reference_models.h"
#include "sintonia/vrft/vrft.h"

namespace sintonia::vrft {
namespace {

constexpr double kFs = 21600.0;
constexpr std::size_t kVout = 0, kIl = 1;

// Eq. 42: u = 10 (sin 2 pi 10 t + sin 2 pi 60 t + ... + sin 2 pi 300 t), 1 s.
std::vector<double> multisine() {
  std::vector<double> u(static_cast<std::size_t>(kFs));
  for (std::size_t k = 0; k < u.size(); ++k) {
    double s = 0.0;
    for (double f : {10.0, 60.0, 100.0, 150.0, 200.0, 300.0}) s += std::sin(2.0 * std::numbers::pi * f * static_cast<double>(k) / kFs);
    u[k] = 10.0 * s;
  }
  return u;
}

plantsim::UpsInverter loaded_inverter() {
  plantsim::UpsInverter::Params p;
  p.load = plantsim::LoadStepSchedule(0.2);
  return plantsim::UpsInverter(p);
}

double k_il(plantsim::UpsInverter& plant, const std::vector<double>& u, double p0) {
  const auto out = simulate_open_loop(plant, {u, std::vector<double>(u.size(), 0.0)});
  Experiment e;
  e.u = u;
  e.y = out[kIl];
  const auto ti = ups_current_model_as_printed(ups_reference_model(p0, 60.0, kFs).td, 300e-6, 0.2);
  const VrftResult r = design_feedback_path({e}, ti, control::FeedbackGain().basis());
  EXPECT_TRUE(r.ok()) << r.reason;
  return r.rho(0);
}

TEST(UpsInverter, InductorCurrentGainMatchesThesisWithItsPrintedModel) {
  auto plant = loaded_inverter();
  const auto u = multisine();
  const double k60 = k_il(plant, u, 0.60), k85 = k_il(plant, u, 0.85), k93 = k_il(plant, u, 0.93);
  std::cout << "K_iL(0.60) = " << k60 << " (thesis 3.955), K_iL(0.85) = " << k85 << " (thesis 3.37), K_iL(0.93) = "
            << k93 << " (thesis 0.758)\n";
  EXPECT_NEAR(k60, 3.955, 0.05 * 3.955);
  EXPECT_NEAR(k85, 3.37, 0.10 * 3.37);
  EXPECT_GT(k60, k85);  // the gain falls as the pole moves out, as in the thesis's Fig. 18
  EXPECT_GT(k85, k93);
}

TEST(UpsInverter, ResonantFourPoleDesignWithCurrentLoopTracks60Hz) {
  auto plant = loaded_inverter();
  const auto u = multisine();
  const double p0 = 0.60;
  const double k = k_il(plant, u, p0);
  // Trial 2: voltage loop open, current loop closed (u_bridge = u - K i_L).
  control::FeedbackGain kg(k);
  const auto trial = simulate_closed_loop(plant, {{&kg, kIl, {}, {}, true}}, u);
  Experiment e;
  e.u = u;
  for (const auto& y : trial.plant_outputs) e.y.push_back(y[kVout]);
  const auto td = ups_reference_model(p0, 60.0, kFs).td;
  Options opt;
  opt.reject_bad_zeros = true;  // the thesis's acceptance rule
  control::ResonantController shape(4, 60.0, kFs);
  const VrftResult r = design_standard({e}, td, shape.basis(), Prefilter::td_one_minus_td(), opt);
  ASSERT_TRUE(r.ok()) << r.reason;
  EXPECT_TRUE(r.diagnostics.warnings.empty());
  // Closed loop on the reference 127 sqrt(2) sin(2 pi 60 t), 0.2 s.
  control::ResonantController cv(4, 60.0, kFs, std::vector<double>(r.rho.data(), r.rho.data() + r.rho.size()));
  control::FeedbackGain k2(k);
  std::vector<double> ref(4320);
  for (std::size_t i = 0; i < ref.size(); ++i)
    ref[i] = 127.0 * std::sqrt(2.0) * std::sin(2.0 * std::numbers::pi * 60.0 * static_cast<double>(i) / kFs);
  const auto sim = simulate_closed_loop(plant, {{&cv, kVout, {}, {}, false}, {&k2, kIl, {}, {}, true}}, ref);
  ASSERT_FALSE(sim.diverged);
  const double j = j_mr(td, ref, sim.loops[0].y);
  // The bridge command over the first cycle (start-up from rest) and over the last two cycles.
  double u_first = 0.0, u_steady = 0.0;
  const auto& ub = sim.loops[1].u;
  for (std::size_t i = 0; i < ub.size(); ++i) {
    if (i < 360) u_first = std::max(u_first, std::abs(ub[i]));
    if (i >= ub.size() - 720) u_steady = std::max(u_steady, std::abs(ub[i]));
  }
  std::cout << "UPS C(z; 4 poles; 0.60) with K_iL = " << k << ": J_MR = " << j << " V^2, max |u| first cycle "
            << u_first << " V, last two cycles " << u_steady << " V\n";
  EXPECT_LT(j, 0.1);           // RMS deviation from Td r below 0.32 V on a 180 V peak
  EXPECT_LT(u_steady, 260.0);  // no DC-bus saturation in steady state (the start-up transient does clip)
}

}  // namespace
}  // namespace sintonia::vrft
