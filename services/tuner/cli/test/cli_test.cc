#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "json_out.h"
#include "sintonia/tuner/commands.h"
#include "sintonia/tuner/csv.h"
#include "sintonia/control/controller.h"
#include "sintonia/control/lpv_controller.h"
#include "sintonia/signal/filter.h"
#include "sintonia/vrft/vrft.h"
#include "sintonia/tuner/spec.h"
#include "test_util.h"

namespace sintonia::tuner {
namespace {

using ::testing::HasSubstr;
using signal::TransferFunction;
using vrft::testing::random_steps;

class CliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("sintonia_cli_test_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string write(const std::string& name, const std::string& text) {
    const auto p = (dir_ / name).string();
    std::ofstream(p) << text;
    return p;
  }
  // G = 0.5/(z - 0.9) driven by random steps (or a constant input): noise-free data.
  std::string pi_data(bool constant = false, bool nan = false) {
    const std::vector<double> u = constant ? std::vector<double>(1000, 1.0) : random_steps(1000, 3);
    auto y = signal::filter(TransferFunction({0.5}, {1.0, -0.9}), u);
    if (nan) y[42] = std::numeric_limits<double>::quiet_NaN();
    return csv("data.csv", {{"u", u}, {"y", y}});
  }
  // A CSV with a t column and the named columns, at full precision.
  std::string csv(const std::string& name, const std::vector<std::pair<std::string, std::vector<double>>>& cols) {
    std::ostringstream os;
    os.precision(17);
    os << "t";
    for (const auto& c : cols) os << "," << c.first;
    os << "\n";
    for (std::size_t k = 0; k < cols.front().second.size(); ++k) {
      os << 0.01 * static_cast<double>(k);
      for (const auto& c : cols) os << "," << c.second[k];
      os << "\n";
    }
    return write(name, os.str());
  }
  // The numbers of a JSON array field ("key": [a, b, ...]) and of a number field, from out_.
  std::vector<double> json_array(const std::string& key) const {
    const testing::Json v = testing::at(testing::document(out_.str()), key);
    EXPECT_TRUE(v.is_array()) << key << " in " << out_.str();
    return v.is_array() ? v.get<std::vector<double>>() : std::vector<double>{};
  }
  double json_number(const std::string& key) const {
    const testing::Json v = testing::at(testing::document(out_.str()), key);
    EXPECT_TRUE(v.is_number()) << key << " in " << out_.str();
    return v.is_number() ? v.get<double>() : 0.0;
  }
  int run(const std::vector<std::string>& args, bool evaluate = false) {
    out_.str("");
    err_.str("");
    return evaluate ? cmd_evaluate(args, out_, err_) : cmd_design(args, out_, err_);
  }
  std::filesystem::path dir_;
  std::ostringstream out_, err_;
};

const char* kPiSpec =
    "# PI for G = 0.5/(z-0.9)\n"
    "method = standard\n"
    "controller = pi\n"
    "reference = explicit\n"
    "td.num = 0.4\n"
    "td.den = 1 -0.6\n"
    "prefilter = td_one_minus_td\n";

TEST_F(CliTest, DesignPrintsExactPiGainsAndExitsZero) {
  const auto spec = write("pi.spec", kPiSpec);
  EXPECT_EQ(run({"--spec", spec, "--data", pi_data()}), kExitOk) << err_.str();
  EXPECT_THAT(out_.str(), HasSubstr("rho            = 0.72"));
  EXPECT_THAT(out_.str(), HasSubstr("varrho         = 0.08"));
  EXPECT_THAT(out_.str(), HasSubstr("status:      ok"));
}

TEST_F(CliTest, JsonOutputCarriesGainsAndDiagnostics) {
  const auto spec = write("pi.spec", kPiSpec);
  EXPECT_EQ(run({"--spec", spec, "--data", pi_data(), "--json"}), kExitOk) << err_.str();
  const std::string j = out_.str();
  EXPECT_EQ(testing::at(testing::document(j), "status"), "ok") << j;
  // 0.72 to rounding: JSON numbers read back exactly, and their last digits depend on the kernels'
  // summation order.
  EXPECT_NEAR(json_number("rho"), 0.72, 1e-12) << j;
  EXPECT_EQ(testing::at(testing::document(j), "samples_used"), 1000) << j;
  EXPECT_EQ(testing::at(testing::document(j), "rank"), 2) << j;
}

TEST_F(CliTest, UnknownSpecKeyIsUsageErrorNamingTheKey) {
  const auto spec = write("bad.spec", std::string(kPiSpec) + "prefliter = unity\n");
  EXPECT_EQ(run({"--spec", spec, "--data", pi_data()}), kExitUsage);
  EXPECT_THAT(err_.str(), HasSubstr("prefliter"));
}

TEST_F(CliTest, NanInDataIsUsageErrorNamingTheSample) {
  const auto spec = write("pi.spec", kPiSpec);
  EXPECT_EQ(run({"--spec", spec, "--data", pi_data(false, true)}), kExitUsage);
  EXPECT_THAT(err_.str(), HasSubstr("y[42] is NaN"));
}

TEST_F(CliTest, MissingColumnNamesIt) {
  const auto spec = write("pi.spec", std::string(kPiSpec) + "columns.y = omega\n");
  EXPECT_EQ(run({"--spec", spec, "--data", pi_data()}), kExitUsage);
  EXPECT_THAT(err_.str(), HasSubstr("no column 'omega'"));
}

TEST_F(CliTest, ConstantInputFailsTheDesignWithExitOne) {
  const auto spec = write("pi.spec", kPiSpec);
  EXPECT_EQ(run({"--spec", spec, "--data", pi_data(true)}), kExitDesignFailed);
  EXPECT_THAT(out_.str(), HasSubstr("u is constant"));
}

TEST_F(CliTest, SetOverridesSpecKeys) {
  const auto spec = write("pi.spec", kPiSpec);
  EXPECT_EQ(run({"--spec", spec, "--data", pi_data(), "--set", "prefilter=unity"}), kExitOk) << err_.str();
  EXPECT_THAT(out_.str(), HasSubstr("prefilter:   unity"));
  EXPECT_THAT(out_.str(), HasSubstr("last 1 row(s)"));
}

TEST_F(CliTest, EvaluateQuadRateLoopReportsJmr) {
  const auto spec = write("rate.spec", "method = flexible\ncontroller = p\nreference = quadcopter_rate\n");
  EXPECT_EQ(run({"--spec", spec, "--plant", "quad_roll", "--loop", "rate", "--gains", "0.09", "--json"}, true), kExitOk)
      << err_.str();
  EXPECT_EQ(testing::at(testing::document(out_.str()), "diverged"), false) << out_.str();
  EXPECT_TRUE(testing::at(testing::document(out_.str()), "j_mr").is_number()) << out_.str();
  EXPECT_EQ(run({"--spec", spec, "--plant", "quad_roll", "--gains", "40"}, true), kExitDiverged) << out_.str();
}

TEST_F(CliTest, EvaluateCstrRunsTheThesisTestOnTheThesisGains) {
  // The LPV thesis's Theta and LTI PID (§4.2) on plantsim::cstr_test_reference(): the same figures
  // as LpvCstr.ThesisGainsReproduceThesisClosedLoopCost (thesis: 1.17e-5 and 1.56e-4).
  const auto spec = write("cstr.spec",
                          "method = lpv\ncontroller = lpv_pid\nlpv.basis_degree = 2\nreference = explicit\n"
                          "td.num = 0.0172 0.015136\ntd.den = 1 -1.64 0.6724\ncolumns.p = p\n");
  EXPECT_EQ(run({"--spec", spec, "--plant", "cstr", "--gains", "0.0516,-4.615,11.87,-1.883,5.186,-7.606,-9.141,60.610,-92.05"},
                true),
            kExitOk)
      << err_.str();
  EXPECT_THAT(out_.str(), HasSubstr("J_MR:        9.31264e-06"));
  EXPECT_THAT(out_.str(), HasSubstr("samples:     1100"));
  EXPECT_EQ(run({"--spec", spec, "--set", "lpv.basis_degree=0", "--plant", "cstr", "--gains", "0.2721,-1.8803,0.4939"}, true),
            kExitOk)
      << err_.str();
  EXPECT_THAT(out_.str(), HasSubstr("J_MR:        0.000158805"));
}

// Every method from a CSV: noise-free data whose ideal controller is in the class (the cases of
// the core's methods_test), so each design must return the known gains.
TEST_F(CliTest, FlexibleRecoversGainAndStaticGainFromCsv) {
  const double a = 0.8699, k0 = 1.0269, rho0 = 0.0897;
  const TransferFunction tbar({(1 - a) * (1 - a)}, {1.0, -2 * a, a * a});
  const TransferFunction g = (1.0 / rho0) * (k0 * tbar) * (TransferFunction() - k0 * tbar).inverse();
  const auto u = signal::filter(TransferFunction::feedback(TransferFunction::gain(0.05), g), random_steps(3000, 21, 40));
  const auto data = csv("flex.csv", {{"u", u}, {"y", signal::filter(g, u)}});
  std::ostringstream spec;
  spec.precision(17);
  spec << "method = flexible\ncontroller = p\nreference = explicit\ntd.num = " << (1 - a) * (1 - a)
       << "\ntd.den = 1 " << -2 * a << " " << a * a << "\n";
  ASSERT_EQ(run({"--spec", write("flex.spec", spec.str()), "--data", data, "--json"}), kExitOk) << err_.str();
  const auto rho = json_array("gain_vector");
  ASSERT_EQ(rho.size(), 1u);
  EXPECT_NEAR(rho[0], rho0, 1e-9);
  EXPECT_NEAR(json_number("k"), k0, 1e-9);
}

TEST_F(CliTest, LpvRecoversThetaFromCsvWithTheScheduleColumn) {
  Eigen::MatrixXd theta0(3, 2);
  theta0 << 4.391, -0.3075, -8.600, 1.487, 4.384, -1.178;
  const TransferFunction td({0.0615, 0.0615 * 0.77}, {1.0, -1.34, 0.4489});
  const std::size_t n = 1350;
  std::vector<double> p(n), u;
  for (std::size_t k = 0; k < n; ++k) p[k] = 1.0 + 0.6 * std::sin(2 * std::numbers::pi * 0.2 * static_cast<double>(k) / 90.0);
  const auto ebar = random_steps(n, 4, 50);
  auto c0 = control::LpvController::pid(control::ScheduleBasis::monomials(1), theta0);
  for (std::size_t k = 0; k < n; ++k) u.push_back(c0.step(ebar[k], p[k]));
  const auto y = signal::filter(TransferFunction(td.num(), signal::poly_sub(td.den(), td.num())), ebar);
  const auto data = csv("lpv.csv", {{"u", u}, {"y", y}, {"sched", p}});
  const auto spec = write("lpv.spec",
                          "method = lpv\ncontroller = lpv_pid\nlpv.basis_degree = 1\nreference = explicit\n"
                          "td.num = 0.0615 0.047355\ntd.den = 1 -1.34 0.4489\ncolumns.p = sched\n");
  ASSERT_EQ(run({"--spec", spec, "--data", data, "--json"}), kExitOk) << err_.str();
  const auto theta = json_array("gain_vector");  // Theta row by row
  ASSERT_EQ(theta.size(), 6u);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 2; ++j) EXPECT_NEAR(theta[static_cast<std::size_t>(2 * i + j)], theta0(i, j), 1e-8) << i << "," << j;
}

TEST_F(CliTest, FeedbackRecoversTheFeedbackGainFromCsv) {
  // u = r - K y around G = 0.5/(z - 0.9) with K = 0.3: Td = G/(1 + K G) = 0.5/(z - 0.75).
  const auto u = random_steps(1500, 8);
  const auto data = csv("fb.csv", {{"u", u}, {"y", signal::filter(TransferFunction({0.5}, {1.0, -0.9}), u)}});
  const auto spec = write("fb.spec", "method = feedback\nreference = explicit\ntd.num = 0.5\ntd.den = 1 -0.75\n");
  ASSERT_EQ(run({"--spec", spec, "--data", data, "--json"}), kExitOk) << err_.str();
  const auto k = json_array("gain_vector");
  ASSERT_EQ(k.size(), 1u);
  EXPECT_NEAR(k[0], 0.3, 1e-9);
}

// u = C_v (r - v) - K i_L with C_v = PI(0.5, 0.05) and K = 0.4; v and i_L from one open-loop run.
struct JointCase {
  TransferFunction gv{{0.1}, signal::poly_mul({1.0, -0.9}, {1.0, -0.8})};
  TransferFunction gi{{0.2, -0.19}, signal::poly_mul({1.0, -0.9}, {1.0, -0.8})};
  TransferFunction td() const {
    const TransferFunction loop = control::PiController(0.5, 0.05).transfer_function() * gv;
    return (loop * (TransferFunction() + loop + 0.4 * gi).inverse()).minreal(1e-9);
  }
  std::string spec() const {
    const TransferFunction t = td();
    std::ostringstream os;
    os.precision(17);
    os << "method = joint\ncontroller = pi\nprefilter = unity\nreference = explicit\ntd.num =";
    for (double c : t.num()) os << " " << c;
    os << "\ntd.den =";
    for (double c : t.den()) os << " " << c;
    os << "\n";
    return os.str();
  }
};

TEST_F(CliTest, JointRecoversTheVoltageControllerAndTheCurrentGainFromOneCsv) {
  const JointCase jc;
  const auto u = random_steps(3000, 6);
  const auto data = csv("joint.csv", {{"u", u}, {"y", signal::filter(jc.gv, u)}, {"i_l", signal::filter(jc.gi, u)}});
  ASSERT_EQ(run({"--spec", write("joint.spec", jc.spec()), "--data", data, "--json"}), kExitOk) << err_.str();
  const auto g = json_array("gain_vector");
  ASSERT_EQ(g.size(), 3u);
  EXPECT_NEAR(g[0], 0.5, 1e-8);
  EXPECT_NEAR(g[1], 0.05, 1e-8);
  EXPECT_NEAR(g[2], 0.4, 1e-8);  // k_il
  EXPECT_TRUE(testing::at(testing::document(out_.str()), "k_il").is_number()) << out_.str();
}

TEST_F(CliTest, IvUsesTheSecondTrialAsTheInstrument) {
  // Two noisy trials of the same input: the CLI must give the library's IV estimate for (trial 1,
  // instrument 2), which differs from the one for the trials swapped and from least squares.
  const auto u = random_steps(2000, 11);
  const auto y = signal::filter(TransferFunction({0.5}, {1.0, -0.9}), u);
  std::mt19937 gen(12);
  std::normal_distribution<double> noise(0.0, 0.05);
  std::vector<double> y1 = y, y2 = y;
  for (auto& v : y1) v += noise(gen);
  for (auto& v : y2) v += noise(gen);
  const auto a = csv("a.csv", {{"u", u}, {"y", y1}}), b = csv("b.csv", {{"u", u}, {"y", y2}});
  const auto spec = write("iv.spec", "method = iv\ncontroller = pi\nreference = explicit\ntd.num = 0.4\ntd.den = 1 -0.6\n");
  ASSERT_EQ(run({"--spec", spec, "--data", a, "--iv-data", b, "--json"}), kExitOk) << err_.str();
  const auto got = json_array("gain_vector");
  ASSERT_EQ(got.size(), 2u);
  const TransferFunction td({0.4}, {1.0, -0.6});
  const auto beta = control::PiController().basis();
  vrft::Experiment e1, e2;
  e1.u = e2.u = u;
  e1.y = y1;
  e2.y = y2;
  vrft::Experiment i1 = e1, i2 = e2;
  i1.y2 = y2;
  i2.y2 = y1;
  const vrft::VrftResult want = vrft::design_iv({i1}, td, beta), swapped = vrft::design_iv({i2}, td, beta);
  const vrft::VrftResult ls = vrft::design_standard({e1}, td, beta);
  ASSERT_TRUE(want.ok() && swapped.ok() && ls.ok());
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(got[static_cast<std::size_t>(i)], want.rho(i), 1e-12 * std::abs(want.rho(i))) << i;
    EXPECT_GT(std::abs(want.rho(i) - swapped.rho(i)), 1e-6) << i;  // the test can tell the files apart
  }
  EXPECT_GT(std::abs(want.rho(0) - ls.rho(0)), 1e-3);
  EXPECT_EQ(run({"--spec", spec, "--data", a}), kExitUsage);  // iv without its second trial
  EXPECT_THAT(err_.str(), HasSubstr("--iv-data"));
}

TEST_F(CliTest, EvaluateJointTakesTheCurrentGainFromItsLastGain) {
  // The same loop two ways: method joint with gains (0.5, 0.05, 0.4), and a PI with --k-il 0.4.
  const JointCase jc;
  const auto joint = write("joint.spec", jc.spec());
  ASSERT_EQ(run({"--spec", joint, "--plant", "ups", "--gains", "0.5,0.05,0.4", "--json"}, true), kExitOk) << err_.str();
  const double j_joint = json_number("j_mr");
  EXPECT_EQ(json_number("k_il"), 0.4);
  std::string pi = jc.spec();
  pi.replace(pi.find("joint"), 5, "standard");
  ASSERT_EQ(run({"--spec", write("pi.spec", pi), "--plant", "ups", "--gains", "0.5,0.05", "--k-il", "0.4", "--json"}, true),
            kExitOk)
      << err_.str();
  EXPECT_EQ(json_number("j_mr"), j_joint);
  EXPECT_EQ(run({"--spec", write("pi0.spec", pi), "--plant", "ups", "--gains", "0.5,0.05", "--json"}, true), kExitOk);
  EXPECT_NE(json_number("j_mr"), j_joint);  // K_iL does change the loop
  // Clear errors: another plant, a second K_iL, a gain short.
  EXPECT_EQ(run({"--spec", joint, "--plant", "cstr", "--gains", "0.5,0.05,0.4"}, true), kExitUsage);
  EXPECT_THAT(err_.str(), HasSubstr("--plant ups"));
  EXPECT_EQ(run({"--spec", joint, "--plant", "ups", "--gains", "0.5,0.05,0.4", "--k-il", "1"}, true), kExitUsage);
  EXPECT_THAT(err_.str(), HasSubstr("drop --k-il"));
  EXPECT_EQ(run({"--spec", joint, "--plant", "ups", "--gains", "0.5,0.05"}, true), kExitUsage);
  EXPECT_THAT(err_.str(), HasSubstr("3 values for method joint"));
}

TEST_F(CliTest, HelpAndBadFlags) {
  EXPECT_EQ(run({"--help"}), kExitOk);
  EXPECT_THAT(out_.str(), HasSubstr("usage: sintonia design"));
  EXPECT_EQ(run({"--bogus"}), kExitUsage);
  EXPECT_EQ(run({"--help"}, true), kExitOk);
  EXPECT_THAT(out_.str(), HasSubstr("usage: sintonia evaluate"));
}

// The bounds of sintonia/vrft/limits.h on a spec: exit 2 naming the key, before any work. The two
// specs below hung the CLI (a 5001-order den's roots; so.delay = 1e9 poles at the origin, 590 MB).
TEST_F(CliTest, TheSpecsThatHungExitTwoAtOnceNamingTheKey) {
  std::string den = "1";
  for (int i = 0; i < 5001; ++i) den += " 0";
  const std::string data = pi_data();
  const std::vector<std::pair<std::string, std::string>> cases{
      {"td.num = 1\ntd.den = " + den + "\n", "spec: td.den: 5002 values, at most 64"},
      {"reference = second_order\nso.settling_time_s = 1\nso.ts_s = 0.01\nso.delay = 1000000000\n",
       "spec: so.delay must be an integer in [0, 61] (got 1000000000)"},
  };
  for (const auto& [spec, message] : cases) {
    const auto t0 = std::chrono::steady_clock::now();
    EXPECT_EQ(run({"--spec", write("hang.spec", spec), "--data", data}), kExitUsage) << message;
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 1.0) << message;
    EXPECT_THAT(err_.str(), HasSubstr(message));
  }
  // At the cap the design runs, and quickly.
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(run({"--spec", write("so.spec", "reference = second_order\nso.settling_time_s = 1\nso.ts_s = 0.01\n"
                                            "so.delay = 61\n"),
                 "--data", data}),
            kExitOk)
      << err_.str();
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 1.0);
}

TEST_F(CliTest, EveryBoundOfTheSpecIsAnInputErrorNamingTheKey) {
  const auto spec = write("pi.spec", kPiSpec);
  const std::string data = pi_data();  // 1000 rows
  std::string many = "1";
  for (int i = 0; i < 64; ++i) many += " 0.5";
  const std::string lpv = "method=lpv", lpv_c = "controller=lpv", q = "lpv.q=1 -1";
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases{
      {{"td.num=" + many}, "spec: td.num: 65 values, at most 64"},
      {{"prefilter=user", "prefilter.num=1", "prefilter.den=" + many}, "spec: prefilter.den: 65 values, at most 64"},
      {{"reference=second_order", "so.settling_time_s=1e5", "so.ts_s=0.01"},
       "spec: so.settling_time_s / so.ts_s: 1e+07 samples, at most 1e+06"},
      {{"reference=quadcopter_velocity", "quad.t_m_s=1e4"},
       "spec: quad.t_m_s / quad.ts_s: 2.43902e+06 samples, at most 1e+06"},
      {{"controller=resonant", "resonant.poles=1000000000"}, "spec: resonant.poles must be an integer in [2, 4]"},
      {{lpv, lpv_c, q, "lpv.n=65"}, "spec: lpv.n must be an integer in [1, 64] (got 65)"},
      {{lpv, lpv_c, q, "lpv.basis_degree=1e12"}, "spec: lpv.basis_degree must be an integer in [0, 63]"},
      {{lpv, lpv_c, q, "lpv.n=16", "lpv.basis_degree=4"},
       "spec: lpv.n x (lpv.basis_degree + 1) = 16 x 5 parameters, at most 64"},
      {{lpv, lpv_c, "lpv.q=" + many}, "spec: lpv.q: 65 values, at most 64"},
      {{lpv, lpv_c, "lpv.q=2 -1"}, "spec: lpv.q must start with q0 = 1"},
      {{"prefilter=spectral", "prefilter.ar_order=65"}, "spec: prefilter.ar_order must be an integer in [1, 64] (got 65)"},
      // Out of range is an error, not clamped: below 0, or every row of an experiment.
      {{"options.skip_initial_rows=-1"}, "spec: options.skip_initial_rows must be an integer in [0, 10000000] (got -1)"},
      {{"options.skip_initial_rows=1000"},
       "spec: options.skip_initial_rows = 1000 skips every row of " + data + " (1000 rows)"},
  };
  for (const auto& [sets, message] : cases) {
    std::vector<std::string> args{"--spec", spec, "--data", data};
    for (const auto& kv : sets) {
      args.push_back("--set");
      args.push_back(kv);
    }
    EXPECT_EQ(run(args), kExitUsage) << message << "\n" << out_.str();
    EXPECT_THAT(err_.str(), HasSubstr(message));
  }
  EXPECT_EQ(run({"--spec", spec, "--data", data, "--set", "options.skip_initial_rows=999"}), kExitDesignFailed);
  EXPECT_EQ(run({"--spec", spec, "--data", data, "--set", "options.skip_initial_rows=10"}), kExitOk) << err_.str();
  EXPECT_THAT(out_.str(), HasSubstr("samples used = 990"));
}

// The designers name their parameters as C++ does (ts_s); the CLI names the spec's keys.
TEST_F(CliTest, DesignerErrorsNameTheSpecKeys) {
  const auto spec = write("pi.spec", kPiSpec);
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases{
      {{"reference=second_order", "so.settling_time_s=1", "so.ts_s=0"}, "spec: so.ts_s must be > 0"},
      {{"reference=second_order", "so.settling_time_s=1", "so.ts_s=0.01", "so.overshoot=2"},
       "spec: so.overshoot must be in [0, 1)"},
      {{"reference=second_order", "so.settling_time_s=1", "so.ts_s=0.01", "so.zero=1"}, "spec: so.zero must be finite"},
      {{"reference=ups", "ups.p0=2"}, "spec: ups.p0 must be in (0, 1)"},
      {{"reference=ups", "ups.p0=0.6", "ups.f0_hz=20000"}, "spec: ups.f0_hz must be in (0, ups.fs_hz/2)"},
      {{"reference=ups_current", "ups.p0=0.6", "ups.y0_s=-1"}, "spec: ups.y0_s must be >= 0"},
      {{"reference=quadcopter_velocity", "quad.overshoot_percent=200"}, "spec: quad.overshoot_percent must be in (0, 100)"},
      {{"reference=quadcopter_velocity", "quad.ts_s=-1"}, "spec: quad.ts_s must be > 0"},
      {{"controller=resonant", "resonant.f0_hz=20000"}, "spec: resonant.f0_hz must be in (0, resonant.fs_hz/2)"},
      {{"td.den=0"}, "spec: transfer function td.den must not be the zero polynomial"},
  };
  for (const auto& [sets, message] : cases) {
    std::vector<std::string> args{"--spec", spec, "--data", pi_data()};
    for (const auto& kv : sets) {
      args.push_back("--set");
      args.push_back(kv);
    }
    EXPECT_EQ(run(args), kExitUsage) << message;
    EXPECT_THAT(err_.str(), HasSubstr(message));
  }
}

// Samples near the double range (1e308) are finite but overflow inside the filters: an input error
// naming the file, on the engine's lane filters and on its sequential ones alike.
TEST_F(CliTest, DataThatOverflowTheFiltersIsAnInputErrorNamingTheFile) {
  std::vector<double> u = random_steps(1000, 3), y = signal::filter(TransferFunction({0.5}, {1.0, -0.9}), u);
  for (auto& v : u) v *= 1e308;
  for (auto& v : y) v = std::clamp(v * 1e308, -1.7e308, 1.7e308);
  const auto data = csv("big.csv", {{"u", u}, {"y", y}});
  const auto spec = write("pi.spec", kPiSpec);
  for (const auto& sets : std::vector<std::vector<std::string>>{
           {}, {"--set", "prefilter=unity"}, {"--set", "method=flexible", "--set", "prefilter=unity"}}) {
    std::vector<std::string> args{"--spec", spec, "--data", data};
    args.insert(args.end(), sets.begin(), sets.end());
    EXPECT_EQ(run(args), kExitUsage) << out_.str() << err_.str();
    EXPECT_THAT(err_.str(), HasSubstr(data + ": the samples are finite but too large to filter (|u| up to "));
    EXPECT_THAT(err_.str(), HasSubstr("|y| up to 1.7e+308): the filters overflow the double range; scale the data"));
  }
}

TEST_F(CliTest, EvaluateBoundsTheSimulatedSamples) {
  const auto spec = write("rate.spec", "method = flexible\ncontroller = p\nreference = quadcopter_rate\n");
  EXPECT_EQ(run({"--spec", spec, "--plant", "quad_roll", "--gains", "0.09", "--duration-s", "1e300"}, true), kExitUsage);
  EXPECT_THAT(err_.str(), HasSubstr("--duration-s: 2.43902e+302 samples at the plant's ts_s 0.0041, must be 1 to 10000000"));
  EXPECT_EQ(run({"--spec", spec, "--plant", "quad_roll", "--gains", "0.09", "--duration-s", "-1"}, true), kExitUsage);
}

TEST(Csv, RowsAndColumnsBeyondTheBoundsNameTheLine) {
  try {
    parse_csv("t,u,y\n0,1,2\n# comment\n1,1,2\n2,1,2\n", "x.csv", 2);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(std::string(e.what()), HasSubstr("x.csv:5: more than 2 rows"));
  }
  EXPECT_EQ(parse_csv("t,u,y\n0,1,2\n1,1,2\n", "x.csv", 2).columns[0].size(), 2u);
  std::string header = "c0";
  for (int i = 1; i < 65; ++i) header += ",c" + std::to_string(i);
  try {
    parse_csv(header + "\n", "x.csv");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "x.csv:1: 65 columns, at most 64");
  }
}

TEST(Csv, AColumnNameTwiceIsRefusedNotGuessed) {
  try {
    parse_csv("# log\nt,y,u,y\n0,1,2,3\n", "x.csv");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "x.csv:2: column 'y' appears twice in the header (columns 2 and 4)");
  }
}

TEST(Csv, ParseErrorNamesLineAndColumn) {
  try {
    parse_csv("t,u,y\n0,1,2\n0,abc,2\n", "x.csv");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(std::string(e.what()), HasSubstr("x.csv:3: column 'u': 'abc' is not a number"));
  }
}

}  // namespace
}  // namespace sintonia::tuner
