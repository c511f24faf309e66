#include "sintonia/controller/excitation.h"

#include <cmath>
#include <complex>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace sintonia::controller {
namespace {

using ::testing::HasSubstr;

ExperimentBounds wide() { return ExperimentBounds{1000.0, 100.0}; }

template <typename F>
std::string message_of(F&& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(no exception)";
}

TEST(MultiSine, ValueAtKIsTheSumOfTones) {
  const MultiSine m({{10.0, 60.0}, 2.0, 1e-3, 1.0, {}}, wide());
  // 2·(sin(0.1π) + sin(0.6π)) at k = 5.
  EXPECT_NEAR(m.value(5), 2.0 * (0.30901699437494742 + 0.95105651629515357), 1e-14);
  EXPECT_DOUBLE_EQ(m.value(0), 0.0);
  EXPECT_EQ(m.length(), 1000);
  EXPECT_DOUBLE_EQ(m.value(1000), 0.0);  // outside the experiment
  EXPECT_DOUBLE_EQ(m.peak_bound(), 4.0);
}

TEST(MultiSine, UpsTrialHasAmplitudeTenOnEveryTone) {
  // Thesis 002 §3.4 procedure: u = 10·Σ sin(2πft), f ∈ {10, 60, 100, 150, 200, 300} Hz, 1 s, 21.6 kHz.
  const double fs = 21600.0;
  const std::vector<double> tones = {10, 60, 100, 150, 200, 300};
  const MultiSine m({tones, 10.0, 1.0 / fs, 1.0, {}}, ExperimentBounds{60.0, 1.0});
  ASSERT_EQ(m.length(), 21600);
  // One second holds an integer number of periods of every tone: the DFT bin of each tone gives
  // its amplitude exactly (up to rounding), and a bin between tones gives 0.
  auto amplitude_at = [&](double f) {
    std::complex<double> acc = 0.0;
    for (std::int64_t k = 0; k < m.length(); ++k) {
      acc += m.value(k) * std::polar(1.0, -2.0 * std::numbers::pi * f * static_cast<double>(k) / fs);
    }
    return 2.0 * std::abs(acc) / static_cast<double>(m.length());
  };
  for (double f : tones) EXPECT_NEAR(amplitude_at(f), 10.0, 1e-9) << f << " Hz";
  EXPECT_NEAR(amplitude_at(80.0), 0.0, 1e-9);
}

TEST(MultiSine, RejectsFieldsByName) {
  EXPECT_THAT(message_of([] { MultiSine({{10.0}, 1.0, 0.0, 1.0, {}}, wide()); }), HasSubstr("ts_s"));
  EXPECT_THAT(message_of([] { MultiSine({{600.0}, 1.0, 1e-3, 1.0, {}}, wide()); }),
              HasSubstr("tones_hz[0] must be in (0, 500)"));
  EXPECT_THAT(message_of([] { MultiSine({{}, 1.0, 1e-3, 1.0, {}}, wide()); }), HasSubstr("tones_hz"));
  EXPECT_THAT(message_of([] { MultiSine({{10.0, 20.0}, 0.6, 1e-3, 1.0, {}}, ExperimentBounds{1.0, 10.0}); }),
              HasSubstr("amplitude * tones (peak bound) must be <= max_amplitude = 1 (got 1.2)"));
  EXPECT_THAT(message_of([] { MultiSine({{10.0}, 1.0, 1e-3, 11.0, {}}, ExperimentBounds{5.0, 10.0}); }),
              HasSubstr("duration_s must be in (0, max_duration_s = 10] (got 11)"));
  EXPECT_THAT(message_of([] { MultiSine({{10.0}, NAN, 1e-3, 1.0, {}}, wide()); }), HasSubstr("amplitude"));
  EXPECT_THAT(message_of([] { MultiSine({{10.0}, 1.0, 1e-3, 1.0, {0.0, 1.0}}, wide()); }),
              HasSubstr("phases_rad"));
}

TEST(Sinusoid, ValueAtK) {
  const Sinusoid s({0.5, 2.0, 0.01, 2.0, std::numbers::pi / 2.0, 0.25}, wide());
  // 0.25 + 0.5·sin(2π·2·0.01·k + π/2) at k = 10: cos(0.4π) = 0.30901699437494745.
  EXPECT_NEAR(s.value(10), 0.25 + 0.5 * 0.30901699437494745, 1e-14);
  EXPECT_NEAR(s.value(0), 0.75, 1e-15);
  EXPECT_EQ(s.length(), 200);
  EXPECT_THAT(message_of([] { Sinusoid({0.9, 2.0, 0.01, 2.0, 0.0, 0.2}, ExperimentBounds{1.0, 10.0}); }),
              HasSubstr("|offset| + amplitude must be <= max_amplitude = 1 (got 1.1)"));
}

TEST(SquareWave, HalfPeriodHighThenLow) {
  const SquareWave w({1.5, 0.01, 1e-3, 0.05, 0.5}, wide());
  ASSERT_EQ(w.length(), 50);
  for (int k = 0; k < 5; ++k) EXPECT_DOUBLE_EQ(w.value(k), 2.0) << k;
  for (int k = 5; k < 10; ++k) EXPECT_DOUBLE_EQ(w.value(k), -1.0) << k;
  EXPECT_DOUBLE_EQ(w.value(10), 2.0);
  EXPECT_DOUBLE_EQ(w.value(49), -1.0);
  EXPECT_DOUBLE_EQ(w.value(50), 0.0);
  EXPECT_THAT(message_of([] { SquareWave({1.0, 0.003, 1e-3, 1.0, 0.0}, wide()); }),
              HasSubstr("period_s must be an even number >= 2 of samples"));
}

TEST(Prbs, Order4SequenceMatchesHandComputedLfsr) {
  // x^4 + x^3 + 1, seed 0001, worked by hand: s → (s >> 1) | ((s0 ⊕ s1) << 3).
  const Prbs p({0.2, 4, 1U, 1, 1e-3, 0.1}, wide());
  const std::vector<int> expected = {1, 0, 0, 0, 1, 0, 0, 1, 1, 0, 1, 0, 1, 1, 1};
  ASSERT_EQ(p.period_draws(), 15);
  for (std::size_t j = 0; j < expected.size(); ++j) {
    EXPECT_EQ(p.bit(static_cast<std::int64_t>(j)) ? 1 : 0, expected[j]) << j;
    EXPECT_DOUBLE_EQ(p.value(static_cast<std::int64_t>(j)), expected[j] ? 0.2 : -0.2);
  }
  EXPECT_DOUBLE_EQ(p.value(15), 0.2);  // wraps to draw 0
}

TEST(Prbs, HoldRepeatsEachBit) {
  const Prbs p({1.0, 4, 1U, 3, 1e-3, 0.1}, wide());
  // Draws 1, 0, 0, 0, 1 held three samples each.
  const std::vector<double> expected = {1, 1, 1, -1, -1, -1, -1, -1, -1, -1, -1, -1, 1, 1, 1};
  for (std::size_t k = 0; k < expected.size(); ++k) EXPECT_DOUBLE_EQ(p.value(static_cast<std::int64_t>(k)), expected[k]) << k;
}

TEST(Prbs, EveryOrderIsMaximalLength) {
  for (int order = 2; order <= 20; ++order) {
    const Prbs p({1.0, order, 1U, 1, 1e-3, 1.0}, wide());
    const std::int64_t n = (std::int64_t{1} << order) - 1;
    ASSERT_EQ(p.period_draws(), n) << order;
    // An m-sequence holds 2^(order−1) ones and has no shorter period.
    std::int64_t ones = 0;
    for (std::int64_t j = 0; j < n; ++j) ones += p.bit(j) ? 1 : 0;
    EXPECT_EQ(ones, std::int64_t{1} << (order - 1)) << order;
    for (std::int64_t d = 1; d < n; ++d) {
      if (n % d != 0) continue;
      bool periodic = true;
      for (std::int64_t j = 0; j < n && periodic; ++j) periodic = p.bit(j) == p.bit(j + d);
      EXPECT_FALSE(periodic) << "order " << order << " has period " << d;
    }
  }
}

TEST(Prbs, RejectsFieldsByName) {
  EXPECT_THAT(message_of([] { Prbs({1.0, 21, 1U, 1, 1e-3, 1.0}, wide()); }), HasSubstr("order must be in [2, 20]"));
  EXPECT_THAT(message_of([] { Prbs({1.0, 4, 0U, 1, 1e-3, 1.0}, wide()); }), HasSubstr("seed must be in [1, 15]"));
  EXPECT_THAT(message_of([] { Prbs({1.0, 4, 16U, 1, 1e-3, 1.0}, wide()); }), HasSubstr("seed"));
  EXPECT_THAT(message_of([] { Prbs({1.0, 4, 1U, 0, 1e-3, 1.0}, wide()); }), HasSubstr("hold_samples must be >= 1"));
  EXPECT_THAT(message_of([] { Prbs({2.0, 4, 1U, 1, 1e-3, 1.0}, ExperimentBounds{1.0, 10.0}); }),
              HasSubstr("amplitude must be <= max_amplitude = 1 (got 2)"));
}

TEST(StepSequence, HoldsEachLevelForItsDuration) {
  const StepSequence s({{0.5, -1.0, 2.0}, {0.003, 0.002, 0.001}, 1e-3}, wide());
  ASSERT_EQ(s.length(), 6);
  const std::vector<double> expected = {0.5, 0.5, 0.5, -1.0, -1.0, 2.0, 0.0};
  for (std::size_t k = 0; k < expected.size(); ++k) EXPECT_DOUBLE_EQ(s.value(static_cast<std::int64_t>(k)), expected[k]) << k;
  EXPECT_DOUBLE_EQ(s.peak_bound(), 2.0);
  EXPECT_THAT(message_of([] { StepSequence({{0.5, 1.0}, {0.003}, 1e-3}, wide()); }),
              HasSubstr("durations_s (count) must be equal to the number of levels (2)"));
  EXPECT_THAT(message_of([] { StepSequence({{0.5}, {0.0001}, 1e-3}, wide()); }), HasSubstr("durations_s[0]"));
  EXPECT_THAT(message_of([] { StepSequence({{0.5, 3.0}, {0.1, 0.1}, 1e-3}, ExperimentBounds{2.0, 1.0}); }),
              HasSubstr("max |levels| must be <= max_amplitude = 2 (got 3)"));
  EXPECT_THAT(message_of([] { StepSequence({{0.5, 1.0}, {0.6, 0.6}, 1e-3}, ExperimentBounds{2.0, 1.0}); }),
              HasSubstr("duration_s (total of the segments) must be <= max_duration_s = 1"));
}

TEST(PulseTrain, PulsesOfEachWidthFollowedByRest) {
  const PulseTrain p({1.0, {0.002, 0.001}, 1e-3, 1.0, true}, wide());
  ASSERT_EQ(p.length(), 6);
  const std::vector<double> expected = {1, 1, 0, 0, -1, 0, 0};
  for (std::size_t k = 0; k < expected.size(); ++k) EXPECT_DOUBLE_EQ(p.value(static_cast<std::int64_t>(k)), expected[k]) << k;
}

TEST(PulseTrain, TimesFiveStretchesEveryPulse) {
  const PulseTrain p({0.5, {0.002, 0.001}, 1e-3, 5.0, false}, wide());
  ASSERT_EQ(p.length(), 30);
  for (int k = 0; k < 10; ++k) EXPECT_DOUBLE_EQ(p.value(k), 0.5) << k;
  for (int k = 10; k < 20; ++k) EXPECT_DOUBLE_EQ(p.value(k), 0.0) << k;
  for (int k = 20; k < 25; ++k) EXPECT_DOUBLE_EQ(p.value(k), 0.5) << k;
  for (int k = 25; k < 30; ++k) EXPECT_DOUBLE_EQ(p.value(k), 0.0) << k;
}

TEST(PulseTrain, QuadcopterDefaultsAtThesisSamplingPeriod) {
  // T = 4.1 ms (thesis 000 §4): widths 2, 1, 0.5, 0.25 s → 488, 244, 122, 61 samples, each
  // followed by as long a rest; ×5 → 2439, 1220, 610, 305.
  const PulseTrain p(quad_pulse_train_spec(0.2, 0.0041), wide());
  EXPECT_EQ(p.length(), 2 * (488 + 244 + 122 + 61));
  EXPECT_DOUBLE_EQ(p.value(487), 0.2);
  EXPECT_DOUBLE_EQ(p.value(488), 0.0);
  EXPECT_DOUBLE_EQ(p.value(2 * 488), -0.2);
  const PulseTrain p5(quad_pulse_train_x5_spec(0.2, 0.0041), wide());
  EXPECT_EQ(p5.length(), 2 * (2439 + 1220 + 610 + 305));
  EXPECT_DOUBLE_EQ(p5.value(2438), 0.2);
  EXPECT_DOUBLE_EQ(p5.value(2439), 0.0);
}

TEST(PulseTrain, RejectsFieldsByName) {
  EXPECT_THAT(message_of([] { PulseTrain({1.0, {}, 1e-3, 1.0, true}, wide()); }), HasSubstr("widths_s"));
  EXPECT_THAT(message_of([] { PulseTrain({1.0, {0.1, -1.0}, 1e-3, 1.0, true}, wide()); }), HasSubstr("widths_s[1]"));
  EXPECT_THAT(message_of([] { PulseTrain({1.0, {0.1}, 1e-3, 0.0, true}, wide()); }), HasSubstr("time_scale"));
  EXPECT_THAT(message_of([] { PulseTrain(quad_pulse_train_x5_spec(0.2, 0.0041), ExperimentBounds{1.0, 30.0}); }),
              HasSubstr("must be <= max_duration_s = 30"));
}

}  // namespace
}  // namespace sintonia::controller
