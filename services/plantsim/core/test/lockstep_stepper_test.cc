#include "sintonia/plantsim/lockstep_stepper.h"

#include <cmath>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "sintonia/plantsim/cstr.h"
#include "sintonia/plantsim/quad_roll_axis.h"

namespace sintonia::plantsim {
namespace {

struct Published {
  std::int64_t step;
  std::int64_t stamp_ns;
  std::vector<double> y;
};

struct Recorder {
  std::vector<Published> samples;
  LockstepStepper::Publish fn() {
    return [this](std::int64_t step, std::int64_t stamp_ns, std::span<const double> y) {
      samples.push_back({step, stamp_ns, std::vector<double>(y.begin(), y.end())});
    };
  }
};

TEST(LockstepStepper, PublishesYZeroOnStartAndAdvancesOnlyOnTheAwaitedStep) {
  QuadRollAxis plant;
  Recorder rec;
  LockstepStepper s(plant, rec.fn());
  const double u[1] = {1.0};
  EXPECT_EQ(s.on_actuation(0, u), ActuationStatus::kNotStarted);
  s.start();
  ASSERT_EQ(rec.samples.size(), 1u);
  EXPECT_EQ(rec.samples[0].step, 0);
  EXPECT_EQ(s.on_actuation(1, u), ActuationStatus::kFuture);
  EXPECT_EQ(rec.samples.size(), 1u);
  EXPECT_EQ(s.on_actuation(0, u), ActuationStatus::kAdvanced);
  ASSERT_EQ(rec.samples.size(), 2u);
  EXPECT_EQ(rec.samples[1].step, 1);
  EXPECT_EQ(rec.samples[1].stamp_ns, 4'100'000);
  EXPECT_EQ(s.on_actuation(0, u), ActuationStatus::kDuplicate);
  EXPECT_EQ(s.on_actuation(1, u), ActuationStatus::kAdvanced);
  EXPECT_EQ(s.on_actuation(0, u), ActuationStatus::kStale);
  EXPECT_EQ(s.step(), 2);
  EXPECT_EQ(rec.samples.size(), 3u);
  const auto& c = s.counters();
  EXPECT_EQ(c.advanced, 2);
  EXPECT_EQ(c.duplicate, 1);
  EXPECT_EQ(c.stale, 1);
  EXPECT_EQ(c.future, 1);
  EXPECT_EQ(c.not_started, 0);  // start() clears the counters
}

TEST(LockstepStepper, TrajectoryDependsOnlyOnAcceptedActuations) {
  // Same controller, once with a clean channel and once with duplicates, stale and future
  // messages interleaved: the published sequence must be identical.
  Cstr a_plant, b_plant;
  Recorder a, b;
  LockstepStepper sa(a_plant, a.fn()), sb(b_plant, b.fn());
  sa.start();
  sb.start();
  // dy/du < 0 for the CSTR: a P loop u = 1 − K(r − y) with K = 4, r = 0.3
  auto control = [](double y) { return 1.0 - 4.0 * (0.3 - y); };
  for (int k = 0; k < 300; ++k) {
    const double ua[1] = {control(a.samples.back().y[0])};
    ASSERT_EQ(sa.on_actuation(k, ua), ActuationStatus::kAdvanced);
    const double ub[1] = {control(b.samples.back().y[0])};
    const double junk[1] = {100.0};
    sb.on_actuation(k + 3, junk);                     // future
    if (k > 1) sb.on_actuation(k - 2, junk);          // stale
    ASSERT_EQ(sb.on_actuation(k, ub), ActuationStatus::kAdvanced);
    EXPECT_EQ(sb.on_actuation(k, junk), ActuationStatus::kDuplicate);
  }
  ASSERT_EQ(a.samples.size(), b.samples.size());
  for (std::size_t i = 0; i < a.samples.size(); ++i) {
    ASSERT_EQ(a.samples[i].step, static_cast<std::int64_t>(i));
    ASSERT_EQ(b.samples[i].step, static_cast<std::int64_t>(i));
    ASSERT_EQ(a.samples[i].y, b.samples[i].y) << i;
  }
  // the loop settles where y is the CSTR equilibrium of its own u (a P loop keeps an offset)
  const double y_end = a.samples.back().y[0];
  EXPECT_NEAR(y_end, Cstr::equilibrium(control(y_end))(1), 1e-9);
  EXPECT_GT(y_end, 0.25);
  EXPECT_LT(y_end, 0.3);
  EXPECT_EQ(sb.counters().future, 300);
  EXPECT_EQ(sb.counters().stale, 298);
  EXPECT_EQ(sb.counters().duplicate, 300);
}

TEST(LockstepStepper, RejectsWrongSizeAndNonFiniteActuation) {
  QuadRollAxis plant;
  Recorder rec;
  LockstepStepper s(plant, rec.fn());
  s.start();
  const double two[2] = {1.0, 2.0};
  const double nan[1] = {std::nan("")};
  const double inf[1] = {std::numeric_limits<double>::infinity()};
  EXPECT_EQ(s.on_actuation(0, two), ActuationStatus::kWrongSize);
  EXPECT_EQ(s.on_actuation(0, nan), ActuationStatus::kNonFinite);
  EXPECT_EQ(s.on_actuation(0, inf), ActuationStatus::kNonFinite);
  EXPECT_EQ(s.step(), 0);
  EXPECT_EQ(s.counters().wrong_size, 1);
  EXPECT_EQ(s.counters().non_finite, 2);
  const double ok[1] = {0.5};
  EXPECT_EQ(s.on_actuation(0, ok), ActuationStatus::kAdvanced);
}

TEST(LockstepStepper, StopsAtTheStepLimit) {
  Cstr plant;
  Recorder rec;
  LockstepStepper s(plant, rec.fn(), 3);
  s.start();
  const double u[1] = {1.0};
  for (int k = 0; k < 3; ++k) EXPECT_EQ(s.on_actuation(k, u), ActuationStatus::kAdvanced);
  EXPECT_TRUE(s.finished());
  EXPECT_EQ(s.on_actuation(3, u), ActuationStatus::kFinished);
  EXPECT_EQ(rec.samples.size(), 4u);  // y(0) … y(3)
  EXPECT_EQ(s.counters().finished, 1);
}

TEST(LockstepStepper, RestartResetsThePlantAndRepublishRepeatsTheLastSample) {
  QuadRollAxis plant;
  Recorder rec;
  LockstepStepper s(plant, rec.fn());
  s.start();
  const double u[1] = {1.0};
  s.on_actuation(0, u);
  s.on_actuation(1, u);
  s.republish();
  ASSERT_EQ(rec.samples.size(), 4u);
  EXPECT_EQ(rec.samples[3].step, 2);
  EXPECT_EQ(rec.samples[3].y, rec.samples[2].y);
  s.start();
  EXPECT_EQ(s.step(), 0);
  EXPECT_EQ(rec.samples.back().step, 0);
  EXPECT_EQ(rec.samples.back().y, rec.samples[0].y);
}

}  // namespace
}  // namespace sintonia::plantsim
