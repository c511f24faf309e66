#include "sintonia/controller/structure_check.h"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "sintonia/controller/controller_factory.h"

namespace sintonia::controller {
namespace {

using ::testing::HasSubstr;

LoopSpec base(ControllerClass s, std::vector<std::string> names) {
  LoopSpec spec;
  spec.loop_id = "loop";
  spec.controller_class = s;
  spec.ts_s = 0.01;
  spec.bounds.assign(names.size(), GainBound{-100.0, 100.0});
  spec.gain_names = std::move(names);
  return spec;
}

TEST(StructureCheck, IntegratingControllersAreAccepted) {
  EXPECT_TRUE(check_structure(base(ControllerClass::CTRL_P, {"kp"}), {1.0}).ok());
  EXPECT_TRUE(check_structure(base(ControllerClass::CTRL_PI, {"rho", "varrho"}), {0.2361, 0.001273}).ok());
  EXPECT_TRUE(check_structure(base(ControllerClass::CTRL_PID, {"kp", "ki", "kd"}), {1.0, 0.1, 0.01}).ok());
  EXPECT_TRUE(check_structure(base(ControllerClass::CTRL_FEEDBACK_GAIN, {"k_il"}), {3.955}).ok());
  LoopSpec lpv = base(ControllerClass::CTRL_LPV_PID, {"t00", "t01", "t10", "t11", "t20", "t21"});
  lpv.lpv_degree = 1;
  // Thesis 001 case 1 Θ.
  EXPECT_TRUE(check_structure(lpv, {4.391, -0.3075, -8.600, 1.487, 4.384, -1.178}).ok());
}

TEST(StructureCheck, ResonantPairOnF0IsAccepted) {
  LoopSpec s = base(ControllerClass::CTRL_RESONANT, {"r0", "r1", "r2", "r3", "r4"});
  s.ts_s = 1.0 / 21600.0;
  s.resonant_f0_hz = 60.0;
  s.resonant_num_poles = 4;
  EXPECT_TRUE(check_structure(s, {1.0, -3.0, 3.5, -1.9, 0.4}).ok());
}

TEST(StructureCheck, ResonantDenominatorOfTheUpsThesis) {
  // docs/methods.md §4: Ω = 2π·60/21600, z² − 2cos(Ω) z + 1 = z² − 1.99970 z + 1.
  const auto den = control::ResonantController::denominator(2, 60.0, 21600.0);
  ASSERT_EQ(den.size(), 3u);
  EXPECT_NEAR(den[1], -1.99970, 5e-6);
  // A linear-TF controller declaring the 60 Hz resonance: the correct denominator passes, the
  // thesis's misprint z² + 0.999856 z + 1 (poles on the unit circle at ≈ 7.2 kHz) is refused as
  // off f0, and a denominator without the pair as missing it.
  LoopSpec s = base(ControllerClass::CTRL_LINEAR_TF, {"b0", "b1", "b2"});
  s.ts_s = 1.0 / 21600.0;
  s.resonant_f0_hz = 60.0;
  s.linear_tf_basis = {{1.0, 0.0, 0.0}, {0.0, 1.0, 0.0}, {0.0, 0.0, 1.0}};
  s.linear_tf_den = den;
  EXPECT_TRUE(check_structure(s, {1.0, -1.7, 0.72}).ok());
  s.linear_tf_den = {1.0, 0.999856, 1.0};
  GainStatus st = check_structure(s, {1.0, -1.7, 0.72});
  EXPECT_EQ(st.code, GainError::kResonantOffF0);
  EXPECT_THAT(st.message, HasSubstr("f0 = 60 Hz (got a pole at 7"));
  s.linear_tf_den = {1.0, -1.0, 0.0};  // integrator and a delay: no resonance
  st = check_structure(s, {1.0, -1.7, 0.72});
  EXPECT_EQ(st.code, GainError::kResonantOffF0);
  EXPECT_THAT(st.message, HasSubstr("the pair is missing"));
}

TEST(StructureCheck, ZeroAcceptanceDependsOnTheGains) {
  LoopSpec s = base(ControllerClass::CTRL_RESONANT, {"r0", "r1", "r2"});
  s.ts_s = 1.0 / 21600.0;
  s.resonant_f0_hz = 60.0;
  s.resonant_num_poles = 2;
  s.require_stable_positive_zeros = true;
  // N = (z − 0.9)(z − 0.8) = z² − 1.7 z + 0.72: zeros inside, positive.
  EXPECT_TRUE(check_structure(s, {1.0, -1.7, 0.72}).ok());
  // N = (z − 1.1)(z − 0.8) = z² − 1.9 z + 0.88: a zero outside the unit circle.
  GainStatus st = check_structure(s, {1.0, -1.9, 0.88});
  EXPECT_EQ(st.code, GainError::kBadZero);
  EXPECT_THAT(st.message, HasSubstr("zero at 1.1+0j"));
  // N = (z + 0.5)(z − 0.8): a zero with negative real part.
  st = check_structure(s, {1.0, -0.3, -0.4});
  EXPECT_EQ(st.code, GainError::kBadZero);
  s.require_stable_positive_zeros = false;
  EXPECT_TRUE(check_structure(s, {1.0, -1.9, 0.88}).ok());
}

TEST(StructureCheck, UnstableLinearDenominatorIsRejectedNamingThePole) {
  LoopSpec s = base(ControllerClass::CTRL_LINEAR_TF, {"b0", "b1"});
  s.linear_tf_basis = {{1.0, 0.0}, {0.0, 1.0}};
  s.linear_tf_den = {1.0, -1.2};  // pole at z = 1.2
  const GainStatus st = check_structure(s, {0.5, 0.1});
  EXPECT_EQ(st.code, GainError::kUnstable);
  EXPECT_THAT(st.message, HasSubstr("pole at 1.2+0j (|z| = 1.2)"));
  s.linear_tf_den = {1.0, -1.0};  // one integrator: allowed
  EXPECT_TRUE(check_structure(s, {0.5, 0.1}).ok());
  s.linear_tf_basis = {{1.0, 0.0, 0.0}, {0.0, 0.0, 1.0}};
  s.linear_tf_den = {1.0, -2.0, 1.0};  // double integrator: only one allowed
  EXPECT_EQ(check_structure(s, {0.5, 0.1}).code, GainError::kUnstable);
}

TEST(StructureCheck, WrongCountForTheClassIsWrongLength) {
  const GainStatus st = check_structure(base(ControllerClass::CTRL_PID, {"kp", "ki"}), {1.0, 0.1});
  EXPECT_EQ(st.code, GainError::kWrongLength);
  EXPECT_THAT(st.message, HasSubstr("values must hold 3 gains for structure pid (got 2)"));
}

TEST(ControllerFactory, BuildsTheSharedClasses) {
  auto c = make_controller(base(ControllerClass::CTRL_PI, {"rho", "varrho"}), {0.2361, 0.001273});
  EXPECT_EQ(c->kind(), "pi");
  // C = 0.2361 + 0.001273 z/(z − 1) on a unit step: u(0) = 0.237373, u(1) = 0.238646.
  EXPECT_NEAR(c->step(1.0), 0.237373, 1e-12);
  EXPECT_NEAR(c->step(1.0), 0.238646, 1e-12);
}

}  // namespace
}  // namespace sintonia::controller
