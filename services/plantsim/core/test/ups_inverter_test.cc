#include "sintonia/plantsim/ups_inverter.h"

#include <cmath>
#include <complex>
#include <numbers>
#include <stdexcept>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "sintonia/plantsim/rk4.h"

namespace sintonia::plantsim {
namespace {

using ::testing::HasSubstr;

void step(UpsInverter& p, double u_v, double i_dist_a = 0.0) {
  const double in[2] = {u_v, i_dist_a};
  p.advance(in);
}

struct Out {
  double v, i;
};

Out read(const UpsInverter& p) {
  double y[2];
  p.outputs(y);
  return {y[0], y[1]};
}

TEST(UpsInverter, LcResonanceIs290p6Hz) {
  UpsInverter ups;
  EXPECT_NEAR(ups.resonance_hz(), 290.5758, 1e-4);
  // with no load and no resistance the discrete poles are e^{±jω0·Ts} exactly
  const auto [ad, bd] = UpsInverter::discretize(ups.params(), 0.0);
  const Eigen::Vector2cd eig = ad.eigenvalues();
  EXPECT_NEAR(std::abs(eig(0)), 1.0, 1e-12);
  const double f_hz = std::abs(std::arg(eig(0))) / (2 * std::numbers::pi * ups.ts_s());
  EXPECT_NEAR(f_hz, ups.resonance_hz(), 1e-8);
}

TEST(UpsInverter, ExactZohMatchesFineRungeKuttaReference) {
  UpsInverter::Params p;
  p.load = LoadStepSchedule::step_and_back(0.0, 0.2, 300, 1500);
  p.r_l_ohm = 0.05;
  UpsInverter ups(p);
  Eigen::Vector2d x = Eigen::Vector2d::Zero();  // [i_L, v_C]
  const double ts = ups.ts_s();
  const int substeps = 1000;
  double max_err_v = 0.0, max_err_i = 0.0;
  for (int k = 0; k < 2160; ++k) {  // 0.1 s: six 60 Hz cycles
    const double u = 180.0 * std::sin(2 * std::numbers::pi * 60.0 * k * ts) +
                     20.0 * std::sin(2 * std::numbers::pi * 300.0 * k * ts);
    const double id = (k > 1000) ? 5.0 : 0.0;
    const double y_s = p.load.admittance_at(k);
    auto f = [&](double, const Eigen::Vector2d& s) {
      return Eigen::Vector2d((u - p.r_l_ohm * s(0) - s(1)) / p.l_f_h,
                             (s(0) - y_s * s(1) - id) / p.c_f_f);
    };
    x = rk4_integrate<2>(f, k * ts, x, ts / substeps, substeps);
    step(ups, u, id);
    const Out y = read(ups);
    max_err_v = std::max(max_err_v, std::abs(y.v - x(1)));
    max_err_i = std::max(max_err_i, std::abs(y.i - x(0)));
  }
  // measured 1.5e-11 V and 8.5e-12 A (3.9e-11 V with 100 RK4 substeps, 3.9e-7 V with 10): the
  // rounding floor of the reference. Peaks are 503 V and 208 A (300 Hz is near the resonance).
  EXPECT_LT(max_err_v, 1e-8);
  EXPECT_LT(max_err_i, 1e-8);
}

TEST(UpsInverter, BridgeVoltageIsClippedToHalfTheBus) {
  UpsInverter clipped, reference;
  for (int k = 0; k < 200; ++k) {
    const double u = (k % 50 < 25) ? 1000.0 : -700.0;
    step(clipped, u);
    EXPECT_DOUBLE_EQ(clipped.last_bridge_v(), u > 0 ? 260.0 : -260.0);
    step(reference, u > 0 ? 260.0 : -260.0);
    ASSERT_DOUBLE_EQ(read(clipped).v, read(reference).v);
    ASSERT_DOUBLE_EQ(read(clipped).i, read(reference).i);
  }
  EXPECT_EQ(clipped.clipped_count(), 200);
  step(clipped, 259.9);
  EXPECT_EQ(clipped.clipped_count(), 200);
  EXPECT_DOUBLE_EQ(clipped.last_bridge_v(), 259.9);
}

TEST(UpsInverter, LoadStepChangesTheLoadAtTheGivenSample) {
  UpsInverter::Params p;
  const std::int64_t at = LoadStepSchedule::sample_of_time(0.030, p.fs_hz);
  EXPECT_EQ(at, 648);
  p.load = LoadStepSchedule::step_and_back(0.0, 0.2, at, 2 * at);
  UpsInverter stepped(p);
  UpsInverter unloaded;
  for (int k = 0; k < 3 * at; ++k) {
    EXPECT_DOUBLE_EQ(stepped.load_admittance_s(), (k >= at && k < 2 * at) ? 0.2 : 0.0) << k;
    const double u = 100.0 * std::sin(2 * std::numbers::pi * 60.0 * k * stepped.ts_s());
    step(stepped, u);
    step(unloaded, u);
    // the load of sample `at` acts over [at·Ts, (at+1)·Ts): the state first differs at at+1
    if (k + 1 <= at) {
      ASSERT_EQ(read(stepped).v, read(unloaded).v) << k;
    } else if (k + 1 == at + 1) {
      ASSERT_NE(read(stepped).v, read(unloaded).v) << k;
    }
  }
}

TEST(UpsInverter, DisturbanceCurrentExcitesTheUndampedLcExactly) {
  // u = 0, no load, i_dist = I: L i' = −v, C v' = i − I ⇒ i = I(1 − cos ω0t), v = −I ω0 L sin ω0t
  UpsInverter ups;
  const double w0 = 2 * std::numbers::pi * ups.resonance_hz();
  const double big_i = 10.0;
  for (int k = 1; k <= 5000; ++k) {
    step(ups, 0.0, big_i);
    const double t = k * ups.ts_s();
    ASSERT_NEAR(read(ups).i, big_i * (1 - std::cos(w0 * t)), 1e-9) << k;
    ASSERT_NEAR(read(ups).v, -big_i * w0 * 1e-3 * std::sin(w0 * t), 1e-9) << k;
  }
}

TEST(UpsInverter, ResistiveLoadSettlesAtTheDcOperatingPoint) {
  // with r_l_ohm, a constant u and the 5 Ω load: v = u·R/(R + r), i_L = v/R
  UpsInverter::Params p;
  p.load = LoadStepSchedule(0.2);
  p.r_l_ohm = 0.1;
  UpsInverter ups(p);
  for (int k = 0; k < 20000; ++k) step(ups, 100.0);
  EXPECT_NEAR(read(ups).v, 100.0 * 5.0 / 5.1, 1e-9);
  EXPECT_NEAR(read(ups).i, 100.0 / 5.1, 1e-9);
}

TEST(UpsInverter, SixtyHertzGainWithTheFiveOhmLoadMatchesTheLcrFilter) {
  // v/u = 1/(1 − ω²LC + jωL/R). The ZOH staircase scales the 60 Hz fundamental by
  // sinc(ωTs/2) = 0.999987: the sampled gain must be |h|·sinc.
  UpsInverter::Params p;
  p.load = LoadStepSchedule(0.2);
  UpsInverter ups(p);
  const double w = 2 * std::numbers::pi * 60.0, ts = ups.ts_s();
  const std::complex<double> h =
      1.0 / std::complex<double>(1 - w * w * p.l_f_h * p.c_f_f, w * p.l_f_h * 0.2);
  const double sinc = std::sin(w * ts / 2) / (w * ts / 2);
  const int n = 21600 / 5;  // 0.2 s; the LC transient (ζ = 0.18) is gone after ~20 ms
  double ss = 0, sc = 0;
  int m = 0;
  for (int k = 0; k < n; ++k) {
    step(ups, 179.6 * std::sin(w * k * ts));
    if (k + 1 > n / 2) {  // the last 0.1 s: exactly six cycles of 360 samples
      const double t = (k + 1) * ts;
      ss += read(ups).v * std::sin(w * t);
      sc += read(ups).v * std::cos(w * t);
      ++m;
    }
  }
  const double amplitude = 2.0 * std::hypot(ss, sc) / m;
  // measured difference 9.5e-9 (what is left is the filtered images of the staircase)
  EXPECT_NEAR(amplitude / 179.6, std::abs(h) * sinc, 1e-6);
  EXPECT_NEAR(std::abs(h), 1.04131, 1e-5);
}

TEST(UpsInverter, SensorNoiseIsSeeded) {
  UpsInverter::Params p;
  p.noise_v_out_v = 0.5;
  p.noise_i_l_a = 0.1;
  p.noise_seed = 9;
  UpsInverter a(p), b(p);
  double first = read(a).v;
  for (int k = 0; k < 100; ++k) {
    ASSERT_EQ(read(a).v, read(b).v);
    ASSERT_EQ(read(a).i, read(b).i);
    step(a, 1.0);
    step(b, 1.0);
  }
  a.reset();
  EXPECT_EQ(read(a).v, first);
}

void expect_throws_naming(const UpsInverter::Params& p, const std::string& field) {
  try {
    UpsInverter u(p);
    ADD_FAILURE() << "no throw for " << field;
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr(field));
  }
}

TEST(UpsInverter, BadParametersThrowNamingTheField) {
  UpsInverter::Params p;
  p.l_f_h = -1e-3;
  expect_throws_naming(p, "l_f_h must be finite and > 0");
  p = {};
  p.c_f_f = std::nan("");
  expect_throws_naming(p, "c_f_f");
  p = {};
  p.fs_hz = 0.0;
  expect_throws_naming(p, "fs_hz");
  p = {};
  p.vcc_v = -520;
  expect_throws_naming(p, "vcc_v");
  p = {};
  p.r_l_ohm = -0.1;
  expect_throws_naming(p, "r_l_ohm");
  EXPECT_THROW(LoadStepSchedule(0.0, {{10, 0.2}, {10, 0.0}}), std::invalid_argument);
  try {
    LoadStepSchedule(0.0, {{10, -0.2}});
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("load_steps[0].admittance_s"));
  }
}

}  // namespace
}  // namespace sintonia::plantsim
