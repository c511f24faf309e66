#include "sintonia/plantsim/quad_roll_axis.h"

#include <cmath>
#include <complex>
#include <numbers>
#include <stdexcept>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace sintonia::plantsim {
namespace {

using ::testing::HasSubstr;

struct Out {
  double rate, angle, velocity;
};

Out read(const QuadRollAxis& q) {
  double y[3];
  q.outputs(y);
  return {y[0], y[1], y[2]};
}

void step(QuadRollAxis& q, double u) {
  const double in[1] = {u};
  q.advance(in);
}

TEST(QuadRollAxis, RateAndAngleStepResponsesMatchAnalyticSolution) {
  QuadRollAxis::Params p;
  QuadRollAxis q(p);
  const double b = p.b_rad_s2, tm = p.t_m_s;
  for (int k = 0; k <= 250; ++k) {
    const double t = k * p.ts_s;
    const double e = std::exp(-t / tm);
    // τ = 1 − e^{−t/Tm}; ω = b∫τ; φ = ∫ω
    const double rate = b * (t - tm * (1.0 - e));
    const double angle = b * (0.5 * t * t - tm * t + tm * tm * (1.0 - e));
    const Out y = read(q);
    ASSERT_NEAR(y.rate, rate, 1e-9) << "k=" << k;
    ASSERT_NEAR(y.angle, angle, 1e-9) << "k=" << k;
    step(q, 1.0);
  }
}

TEST(QuadRollAxis, DiscretisedRateModelHasThePropulsionPoleAndAnIntegrator) {
  QuadRollAxis q;
  // ad is block lower-triangular: its diagonal holds the discrete poles
  EXPECT_NEAR(q.ad()(0, 0), std::exp(-0.0041 / 0.0136), 1e-15);
  EXPECT_NEAR(q.ad()(0, 0), 0.7397, 5e-5);  // the thesis's p_m (eq. 19)
  EXPECT_DOUBLE_EQ(q.ad()(1, 1), 1.0);
  EXPECT_DOUBLE_EQ(q.ad()(2, 2), 1.0);
}

TEST(QuadRollAxis, VelocitySubmodelMatchesIdentifiedG3Pole) {
  // With the angle held at φ0 (no command, zero rate), v(k+1) = a3·v(k) + b3·φ0 exactly:
  // G3(z) = b3/(z − a3), a3 = e^{−k·Ts}, b3 = g(1 − a3)/k.
  QuadRollAxis::Params p;
  p.angle0_rad = 0.1;
  QuadRollAxis q(p);
  const double a3 = std::exp(-p.k_drag_per_m * p.ts_s);
  const double b3 = p.g_m_s2 * (1.0 - a3) / p.k_drag_per_m;
  EXPECT_NEAR(q.ad()(3, 3), a3, 1e-15);
  EXPECT_NEAR(a3, 0.9990, 5e-5);  // the thesis's identified pole, eq. (25)
  double v_prev = read(q).velocity;
  for (int k = 0; k < 2000; ++k) {
    step(q, 0.0);
    const Out y = read(q);
    ASSERT_NEAR(y.angle, 0.1, 1e-15);
    ASSERT_NEAR(y.velocity, a3 * v_prev + b3 * 0.1, 1e-12) << "k=" << k;
    v_prev = y.velocity;
  }
  // DC gain of G3: g/k m/s per rad
  EXPECT_NEAR(b3 / (1.0 - a3), p.g_m_s2 / p.k_drag_per_m, 1e-9);
  EXPECT_NEAR(b3, 0.040201, 1e-6);
  // The thesis identified 0.04420 from flight-simulator data; this linear model with g = 9.81 has
  // b3 ≈ g·Ts = 0.04020, 9.0 % lower. The difference is in the data the thesis fitted, not in the
  // discretisation: document it rather than tune g.
  EXPECT_NEAR(b3 / 0.04420, 0.9095, 1e-3);
}

TEST(QuadRollAxis, ActuatorLimitsClipTheCommand) {
  QuadRollAxis::Params p;
  p.u_min = -0.5;
  p.u_max = 0.5;
  QuadRollAxis clipped(p);
  QuadRollAxis reference;  // no limits, fed the clipped command
  for (int k = 0; k < 100; ++k) {
    const double u = (k < 50) ? 2.0 : -3.0;
    step(clipped, u);
    step(reference, k < 50 ? 0.5 : -0.5);
    const Out a = read(clipped), b = read(reference);
    ASSERT_DOUBLE_EQ(a.rate, b.rate);
    ASSERT_DOUBLE_EQ(a.angle, b.angle);
  }
  EXPECT_EQ(clipped.clipped_count(), 100);
  step(clipped, 0.25);
  EXPECT_EQ(clipped.clipped_count(), 100);
}

TEST(QuadRollAxis, SensorNoiseIsReproducibleWithASeedAndZeroMean) {
  QuadRollAxis::Params p;
  p.noise_rate_rad_s = 0.1;
  p.noise_angle_rad = 0.01;
  p.noise_velocity_m_s = 0.05;
  p.noise_seed = 42;
  QuadRollAxis a(p), b(p);
  p.noise_seed = 43;
  QuadRollAxis c(p);
  std::vector<double> first;
  const int n = 100000;
  double sum[3] = {0, 0, 0}, sum2[3] = {0, 0, 0};
  int differ = 0;
  for (int k = 0; k < n; ++k) {
    const Out ya = read(a), yb = read(b), yc = read(c);
    ASSERT_EQ(ya.rate, yb.rate);
    ASSERT_EQ(ya.angle, yb.angle);
    ASSERT_EQ(ya.velocity, yb.velocity);
    if (ya.rate != yc.rate) ++differ;
    if (k < 100) first.push_back(ya.rate);
    const double v[3] = {ya.rate, ya.angle, ya.velocity};
    for (int i = 0; i < 3; ++i) {
      sum[i] += v[i];
      sum2[i] += v[i] * v[i];
    }
    step(a, 0.0);
    step(b, 0.0);
    step(c, 0.0);
  }
  EXPECT_EQ(differ, n);
  const double sigma[3] = {0.1, 0.01, 0.05};
  for (int i = 0; i < 3; ++i) {
    const double mean = sum[i] / n;
    const double sd = std::sqrt(sum2[i] / n - mean * mean);
    // 4.5 standard errors: 4.5·σ/√N for the mean, 4.5·σ/√(2N) for the standard deviation
    EXPECT_LT(std::abs(mean), 4.5 * sigma[i] / std::sqrt(n)) << i;
    EXPECT_NEAR(sd, sigma[i], 4.5 * sigma[i] / std::sqrt(2.0 * n)) << i;
  }
  a.reset();
  for (int k = 0; k < 100; ++k) {
    ASSERT_EQ(read(a).rate, first[static_cast<std::size_t>(k)]) << k;
    step(a, 0.0);
  }
}

// Amplitude of the f_hz component of x by least squares on [sin, cos, 1] (drops the DC offset).
double amplitude_at(const std::vector<double>& x, double f_hz, double ts_s, int from) {
  Eigen::MatrixXd phi(static_cast<Eigen::Index>(x.size()) - from, 3);
  Eigen::VectorXd y(phi.rows());
  for (Eigen::Index r = 0; r < phi.rows(); ++r) {
    const double t = static_cast<double>(r + from) * ts_s;
    phi(r, 0) = std::sin(2 * std::numbers::pi * f_hz * t);
    phi(r, 1) = std::cos(2 * std::numbers::pi * f_hz * t);
    phi(r, 2) = 1.0;
    y(r) = x[static_cast<std::size_t>(r + from)];
  }
  const Eigen::Vector3d c = phi.colPivHouseholderQr().solve(y);
  return std::hypot(c(0), c(1));
}

TEST(QuadRollAxis, ButterworthMeasurementFilterIsMinus3dBAt10Hz) {
  QuadRollAxis::Params p;
  QuadRollAxis raw(p);
  p.filter_cutoff_hz = 10.0;
  QuadRollAxis filtered(p);
  for (double f_hz : {10.0, 2.0, 40.0}) {
    raw.reset();
    filtered.reset();
    std::vector<double> r, y;
    for (int k = 0; k < 3000; ++k) {
      r.push_back(read(raw).rate);
      y.push_back(read(filtered).rate);
      const double u = std::sin(2 * std::numbers::pi * f_hz * k * p.ts_s);
      step(raw, u);
      step(filtered, u);
    }
    const double gain = amplitude_at(y, f_hz, p.ts_s, 1000) / amplitude_at(r, f_hz, p.ts_s, 1000);
    // The digital Butterworth (bilinear, pre-warped) has |H| = 1/√(1 + (tan(πf/fs)/tan(πfc/fs))⁴)
    const double fs = 1.0 / p.ts_s;
    const double ratio = std::tan(std::numbers::pi * f_hz / fs) / std::tan(std::numbers::pi * 10.0 / fs);
    EXPECT_NEAR(gain, 1.0 / std::sqrt(1.0 + std::pow(ratio, 4)), 1e-6) << f_hz;
    if (f_hz == 10.0) {
      EXPECT_NEAR(20 * std::log10(gain), -3.0103, 1e-4);
    }
  }
}

TEST(QuadRollAxis, MeasurementFilterStartsAtRestOnTheInitialState) {
  QuadRollAxis::Params p;
  p.filter_cutoff_hz = 10.0;
  p.angle0_rad = 0.2;
  QuadRollAxis q(p);
  for (int k = 0; k < 10; ++k) {
    ASSERT_NEAR(read(q).angle, 0.2, 1e-12) << k;
    step(q, 0.0);
  }
}

TEST(QuadRollAxis, ConstantWindDrivesVelocityToTheWind) {
  QuadRollAxis::Params p;
  p.wind_const_m_s = 3.0;
  QuadRollAxis q(p);
  const double a3 = std::exp(-p.k_drag_per_m * p.ts_s);
  for (int k = 0; k <= 5000; ++k) {
    // v' = −k(v − w): v(k) = w(1 − a3^k)
    ASSERT_NEAR(read(q).velocity, 3.0 * (1.0 - std::pow(a3, k)), 1e-11) << k;
    step(q, 0.0);
  }
}

TEST(QuadRollAxis, GustFollowsOneMinusCosine) {
  QuadRollAxis::Params p;
  p.gust_amplitude_m_s = 4.0;
  p.gust_start_s = 1.0;
  p.gust_duration_s = 2.0;
  QuadRollAxis q(p);
  while (q.sample_index() * p.ts_s < 0.99) {
    EXPECT_EQ(q.wind_m_s(), 0.0);
    step(q, 0.0);
  }
  double peak = 0.0;
  for (int k = 0; k < 1000; ++k) {
    const double t = static_cast<double>(q.sample_index()) * p.ts_s;
    const double expect =
        (t >= 1.0 && t <= 3.0) ? 2.0 * (1.0 - std::cos(std::numbers::pi * (t - 1.0))) : 0.0;
    ASSERT_NEAR(q.wind_m_s(), expect, 1e-12);
    peak = std::max(peak, q.wind_m_s());
    step(q, 0.0);
  }
  EXPECT_NEAR(peak, 4.0, 1e-3);
}

TEST(QuadRollAxis, TurbulenceHasTheConfiguredStandardDeviationAndIsSeeded) {
  QuadRollAxis::Params p;
  p.turbulence_std_m_s = 1.5;
  p.turbulence_tau_s = 1.0;
  p.noise_seed = 7;
  QuadRollAxis a(p), b(p);
  const int n = 500000;
  double sum = 0, sum2 = 0;
  for (int k = 0; k < n; ++k) {
    ASSERT_EQ(a.wind_m_s(), b.wind_m_s());
    sum += a.wind_m_s();
    sum2 += a.wind_m_s() * a.wind_m_s();
    step(a, 0.0);
    step(b, 0.0);
  }
  const double mean = sum / n;
  const double sd = std::sqrt(sum2 / n - mean * mean);
  // AR(1) with a = e^{−Ts/τ}: N(1 − a²)/(1 + a²) ≈ 2050 effective samples for the variance
  // (standard error of sd ≈ 1.6 %) and N(1 − a)/(1 + a) ≈ 1025 for the mean (standard error
  // ≈ 0.047 m/s); 4.5 standard errors of each:
  EXPECT_NEAR(sd, 1.5, 1.5 * 0.07);
  EXPECT_LT(std::abs(mean), 0.21);
}

TEST(QuadRollAxis, ResetRestoresTheInitialState) {
  QuadRollAxis q;
  for (int k = 0; k < 10; ++k) step(q, 1.0);
  q.reset();
  const Out y = read(q);
  EXPECT_EQ(y.rate, 0.0);
  EXPECT_EQ(y.angle, 0.0);
  EXPECT_EQ(q.sample_index(), 0);
}

void expect_throws_naming(const QuadRollAxis::Params& p, const std::string& field) {
  try {
    QuadRollAxis q(p);
    ADD_FAILURE() << "no throw for " << field;
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr(field));
  }
}

TEST(QuadRollAxis, BadParametersThrowNamingTheField) {
  const double nan = std::nan("");
  QuadRollAxis::Params p;
  p.ts_s = 0.0;
  expect_throws_naming(p, "ts_s");
  p = {};
  p.ts_s = -1.0;
  expect_throws_naming(p, "ts_s must be finite and > 0 (got -1)");
  p = {};
  p.ts_s = nan;
  expect_throws_naming(p, "ts_s");
  p = {};
  p.t_m_s = -0.01;
  expect_throws_naming(p, "t_m_s");
  p = {};
  p.b_rad_s2 = nan;
  expect_throws_naming(p, "b_rad_s2");
  p = {};
  p.k_drag_per_m = -1;
  expect_throws_naming(p, "k_drag_per_m");
  p = {};
  p.u_min = 1.0;
  p.u_max = 1.0;
  expect_throws_naming(p, "u_min must be < u_max");
  p = {};
  p.noise_rate_rad_s = -0.1;
  expect_throws_naming(p, "noise_rate_rad_s");
  p = {};
  p.filter_cutoff_hz = 130.0;  // above Nyquist (122 Hz)
  expect_throws_naming(p, "filter_cutoff_hz");
  p = {};
  p.gust_duration_s = 0.0;
  expect_throws_naming(p, "gust_duration_s");
  p = {};
  p.turbulence_tau_s = nan;
  expect_throws_naming(p, "turbulence_tau_s");
}

}  // namespace
}  // namespace sintonia::plantsim
