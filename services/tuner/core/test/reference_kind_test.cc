// The one builder of Td: each kind's word, and each kind built by its designer.
#include "sintonia/vrft/reference_kind.h"

#include <gtest/gtest.h>

#include "sintonia/vrft/reference_models.h"

namespace sintonia::vrft {
namespace {

void expect_same(const TransferFunction& a, const TransferFunction& b) {
  EXPECT_EQ(a.num(), b.num());
  EXPECT_EQ(a.den(), b.den());
}

TEST(ReferenceKind, EveryKindReadsBackFromItsWord) {
  for (const char* word : {"explicit", "quadcopter_rate", "quadcopter_angle", "quadcopter_velocity", "ups",
                           "ups_current", "ups_current_as_printed", "second_order"}) {
    const auto k = reference_kind_from_string(word);
    ASSERT_TRUE(k.has_value()) << word;
    EXPECT_EQ(to_string(*k), word);
  }
  EXPECT_FALSE(reference_kind_from_string("REF_UPS").has_value());
}

TEST(ReferenceKind, EachKindIsItsDesignersModel) {
  ReferenceParams p;
  p.t_m_s = 0.0136;
  p.ts_s = 0.0041;
  const auto quad = quadcopter_reference_models(0.0136, 0.0041, 5.0);
  expect_same(make_reference_model(ReferenceKind::kQuadcopterRate, p).td, quad.t1d_shape);
  expect_same(make_reference_model(ReferenceKind::kQuadcopterAngle, p).td, quad.t2d_shape);
  expect_same(make_reference_model(ReferenceKind::kQuadcopterVelocity, p).td, quad.t3d);
  EXPECT_EQ(make_reference_model(ReferenceKind::kQuadcopterVelocity, p).description, "quadcopter_velocity");

  p.p0 = 0.75;
  p.y0_s = 0.2;
  const auto ups = ups_reference_model(0.75, 60.0, 21600.0);
  const ReferenceModel u = make_reference_model(ReferenceKind::kUps, p);
  expect_same(u.td, ups.td);
  EXPECT_EQ(u.description, "ups (z0 = " + std::to_string(ups.z0) + ", k = " + std::to_string(ups.k) + ")");
  expect_same(make_reference_model(ReferenceKind::kUpsCurrent, p).td, ups_current_model(ups.td, 300e-6, 21600.0, 0.2));
  expect_same(make_reference_model(ReferenceKind::kUpsCurrentAsPrinted, p).td,
              ups_current_model_as_printed(ups.td, 300e-6, 0.2));

  p.settling_time_s = 1.0;
  p.overshoot = 0.1;
  p.ts_s = 0.01;
  p.delay_samples = 2;
  expect_same(make_reference_model(ReferenceKind::kSecondOrder, p).td, second_order_model(1.0, 0.1, 0.01, std::nullopt, 2));
  p.model = TransferFunction({0.4}, {1.0, -0.6});
  expect_same(make_reference_model(ReferenceKind::kExplicit, p).td, p.model);
}

TEST(ReferenceKind, ADesignersErrorNamesItsParameter) {
  ReferenceParams p;
  p.p0 = 2.0;
  try {
    make_reference_model(ReferenceKind::kUps, p);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("p0 must be in (0, 1)"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace sintonia::vrft
