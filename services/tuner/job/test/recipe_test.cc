// Recipes: reference models from the request (numbers of methods.md), rejections by field.
#include <cmath>

#include <gtest/gtest.h>

#include "sintonia/tuner/recipe.h"

namespace sintonia::tuner {
namespace {

TEST(ReferenceModelFromSpec, QuadcopterModelsFromTmAndT) {
  wire::ReferenceModelSpec s;
  s.kind = wire::ReferenceModelKind::REF_QUAD_RATE;
  s.params = {{"t_m_s", 0.0136}};
  const auto rate = reference_model_from_spec(s, 0.0041);
  EXPECT_NEAR(rate.poles()(0).real(), 0.8699, 5e-5);  // a1 = (1 + p_m)/2
  s.kind = wire::ReferenceModelKind::REF_QUAD_ANGLE;
  EXPECT_NEAR(reference_model_from_spec(s, 0.0041).poles()(0).real(), 0.9566, 5e-5);
  s.kind = wire::ReferenceModelKind::REF_QUAD_VELOCITY;
  const auto t3 = reference_model_from_spec(s, 0.0041);
  EXPECT_NEAR(t3.zeros()(0).real(), 0.99462, 5e-6);
  EXPECT_NEAR(t3.dc_gain(), 1.0, 1e-9);
}

TEST(ReferenceModelFromSpec, UpsModelHasUnitGainAt60Hz) {
  wire::ReferenceModelSpec s;
  s.kind = wire::ReferenceModelKind::REF_UPS_RESONANT;
  s.params = {{"p0", 0.75}};
  const auto td = reference_model_from_spec(s, 1.0 / 21600.0);
  EXPECT_NEAR(std::abs(td.freq_response_hz(60.0, 21600.0)), 1.0, 1e-9);
}

TEST(ReferenceModelFromSpec, MissingParameterNamesIt) {
  wire::ReferenceModelSpec s;
  s.kind = wire::ReferenceModelKind::REF_QUAD_RATE;
  try {
    reference_model_from_spec(s, 0.0041);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "reference_model.params.t_m_s is required");
  }
}

}  // namespace
}  // namespace sintonia::tuner
