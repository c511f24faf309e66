// Bad input must fail with a specific message naming the field.
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "sintonia/control/controller.h"
#include "sintonia/control/lpv_controller.h"
#include "sintonia/vrft/vrft.h"
#include "test_util.h"

namespace sintonia::vrft {
namespace {

using signal::TransferFunction;
using ::testing::HasSubstr;

const TransferFunction kG({0.5}, {1.0, -0.9});
const TransferFunction kTd({0.4}, {1.0, -0.6});

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "<no std::invalid_argument thrown>";
}

Experiment good() { return testing::lti_experiment(kG, testing::random_steps(500, 1)); }

TEST(BadInput, NanInOutputNamesFieldAndIndex) {
  Experiment e = good();
  e.y[17] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT(message_of([&] { design_standard({e}, kTd, control::PiController().basis()); }),
              HasSubstr("y[17] is NaN"));
}

TEST(BadInput, InfInInputNamesField) {
  Experiment e = good();
  e.u[3] = std::numeric_limits<double>::infinity();
  EXPECT_THAT(message_of([&] { design_standard({e}, kTd, control::PiController().basis()); }),
              HasSubstr("u[3] is Inf"));
}

TEST(BadInput, NanOrInfAnywhereInALongRecordNamesTheFirstOne) {
  // The engine checks u and y block by block as it filters them (whole blocks in the lane kernels,
  // the last partial block and the instrument run elsewhere): each position still gets its message.
  const Experiment base = testing::lti_experiment(kG, testing::random_steps(100000 + 77, 4));
  const auto basis = control::PidController().basis();
  struct Case {
    const char* field;
    std::size_t at;
    double v;
    const char* message;
  } cases[] = {{"y", 70003, std::nan(""), "y[70003] is NaN"},
               {"u", 512, std::numeric_limits<double>::infinity(), "u[512] is Inf"},
               {"u", 100000 + 76, -std::numeric_limits<double>::infinity(), "u[100076] is Inf"},
               {"y", 100000 + 5, std::nan(""), "y[100005] is NaN"}};
  for (const auto& c : cases) {
    Experiment e = base;
    (std::string(c.field) == "u" ? e.u : e.y)[c.at] = c.v;
    Experiment later = e;
    if (c.at + 1 < later.y.size()) later.y[c.at + 1] = std::nan("");  // the first bad one is named
    EXPECT_THAT(message_of([&] { design_standard({base, later}, kTd, basis); }),
                HasSubstr(std::string("experiment 1: ") + c.message));
  }
  Experiment iv = base;
  iv.y2 = base.y;
  iv.y2[99999] = std::nan("");
  EXPECT_THAT(message_of([&] { design_iv({iv}, kTd, basis); }), HasSubstr("y2[99999] is NaN"));
}

TEST(BadInput, LengthMismatchNamesField) {
  Experiment e = good();
  e.y.pop_back();
  EXPECT_THAT(message_of([&] { design_standard({e}, kTd, control::PiController().basis()); }),
              HasSubstr("y has 499 samples but u has 500 (length mismatch)"));
}

TEST(BadInput, TooFewSamples) {
  Experiment e = good();
  e.u.resize(3);
  e.y.resize(3);
  EXPECT_THAT(message_of([&] { design_standard({e}, kTd, control::PiController().basis()); }),
              HasSubstr("too few samples in u (3"));
}

TEST(BadInput, ConstantInputIsRankDeficiencyNamingU) {
  Experiment e;
  e.u.assign(500, 1.0);
  e.y = signal::filter(kG, e.u);
  const VrftResult r = design_standard({e}, kTd, control::PiController().basis());
  EXPECT_EQ(r.status, Status::kRankDeficient);
  EXPECT_THAT(r.reason, HasSubstr("u is constant"));
  Experiment z;
  z.u.assign(500, 0.0);
  z.y.assign(500, 0.0);
  const VrftResult rz = design_standard({z}, kTd, control::PiController().basis());
  EXPECT_EQ(rz.status, Status::kRankDeficient);
  EXPECT_EQ(rz.diagnostics.rank, 0u);
}

TEST(BadInput, ImproperReferenceModel) {
  const TransferFunction improper({1.0, 0.0, 0.0}, {1.0, -0.5});
  EXPECT_THAT(message_of([&] { design_standard({good()}, improper, control::PiController().basis()); }),
              HasSubstr("td must be proper"));
}

TEST(BadInput, UnstableReferenceModel) {
  const TransferFunction unstable({0.4}, {1.0, -1.2});
  EXPECT_THAT(message_of([&] { design_standard({good()}, unstable, control::PiController().basis()); }),
              HasSubstr("td must be stable"));
}

TEST(BadInput, NonMinimumPhaseTdWithUnityPrefilter) {
  // Td with a zero at z = 2: (1-Td)/Td is unstable unless L contains Td.
  const TransferFunction td({0.1, -0.2}, {1.0, -0.5, 0.06});
  EXPECT_THAT(message_of([&] { design_standard({good()}, td, control::PiController().basis(), Prefilter::unity()); }),
              HasSubstr("outside the unit circle"));
  EXPECT_NO_THROW(design_standard({good()}, td, control::PiController().basis(), Prefilter::td_one_minus_td()));
}

// limits.h: a polynomial of more than kMaxTfCoefficients is refused before its roots (O(n^3)).
TEST(BadInput, TransferFunctionsBeyondTheCoefficientBoundNameTheirPolynomial) {
  signal::Poly den(5003, 0.0);
  den[0] = 1.0;
  const TransferFunction big({1.0}, den);
  EXPECT_EQ(message_of([&] { design_standard({good()}, big, control::PiController().basis()); }),
            "td.den: 5003 coefficients, at most 64");
  EXPECT_EQ(message_of([&] { design_standard({good()}, kTd, control::PiController().basis(), Prefilter::custom(big)); }),
            "prefilter.den: 5003 coefficients, at most 64");
  EXPECT_EQ(message_of([&] { design_feedback_path({good()}, kTd, control::FeedbackGain().basis(), Prefilter::custom(big)); }),
            "prefilter.den: 5003 coefficients, at most 64");
  LpvStructure s;
  s.q.assign(65, 0.0);
  s.q[0] = 1.0;
  Experiment e = good();
  e.p.assign(e.u.size(), 1.0);
  EXPECT_EQ(message_of([&] { design_lpv({e}, kTd, s); }), "structure.q: 65 coefficients, at most 64");
  s.q = {1.0, -1.0};
  s.n = 33;  // x 2 basis functions
  EXPECT_EQ(message_of([&] { design_lpv({e}, kTd, s); }), "structure: n x basis = 33 x 2 parameters, at most 64");
  // At the bound: Td = 0.5/z^63.
  signal::Poly den64(64, 0.0);
  den64[0] = 1.0;
  EXPECT_NO_THROW(validate_reference_model(TransferFunction({0.5}, den64)));
}

// Samples near the double range are finite, yet overflow inside the filters: an input error
// naming the experiment, whichever filter overflows (the lane kernels check sums of samples, the
// sequential filters' Inf reaches the QR).
TEST(BadInput, DataThatOverflowTheFiltersNameTheExperiment) {
  Experiment e = good();
  for (auto& v : e.u) v *= 1e308;
  for (auto& v : e.y) v = std::clamp(v * 1e308, -1.7e308, 1.7e308);
  e.name = "big";
  const auto pi = control::PiController().basis();
  Experiment instrumented = e;
  instrumented.y2 = e.y;
  for (const auto& m : {message_of([&] { design_standard({e}, kTd, pi); }),
                        message_of([&] { design_standard({e}, kTd, pi, Prefilter::unity()); }),
                        message_of([&] { design_flexible({e}, kTd, pi, Prefilter::unity()); }),
                        message_of([&] { design_iv({instrumented}, kTd, pi); })})
    EXPECT_THAT(m, HasSubstr("big: the samples are finite but too large to filter (|u| up to ")) << m;
}

TEST(BadInput, LpvNeedsScheduleAndScheduleOutOfRangeAtUseTime) {
  EXPECT_THAT(message_of([&] { design_lpv({good()}, kTd, LpvStructure{}); }), HasSubstr("p (scheduling signal) is required"));
  Experiment e = good();
  e.p.assign(e.u.size(), 1.0);
  e.p[5] = std::nan("");
  EXPECT_THAT(message_of([&] { design_lpv({e}, kTd, LpvStructure{}); }), HasSubstr("p[5] is NaN"));
  auto c = control::LpvController::pid(control::ScheduleBasis::monomials(1), Eigen::MatrixXd::Zero(3, 2), {0.6, 1.4});
  try {
    c.coefficients_at(0.5);
    FAIL();
  } catch (const std::out_of_range& ex) {
    EXPECT_THAT(std::string(ex.what()), HasSubstr("outside the schedule range [0.6"));
  }
}

TEST(BadInput, EmptyExperimentsAndBasis) {
  EXPECT_THAT(message_of([&] { design_standard({}, kTd, control::PiController().basis()); }),
              HasSubstr("experiments must not be empty"));
  EXPECT_THAT(message_of([&] { design_standard({good()}, kTd, {}); }), HasSubstr("beta"));
}

}  // namespace
}  // namespace sintonia::vrft
