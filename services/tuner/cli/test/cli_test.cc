#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "commands.h"
#include "csv.h"
#include "sintonia/signal/filter.h"
#include "spec.h"

namespace sintonia::tuner {
namespace {

using ::testing::HasSubstr;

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
  // G = 0.5/(z - 0.9) driven by random steps: noise-free data.
  std::string pi_data(bool constant = false, bool nan = false) {
    std::mt19937 gen(3);
    std::uniform_real_distribution<double> d(-1, 1);
    std::vector<double> u(1000);
    double lv = 0;
    for (std::size_t k = 0; k < u.size(); ++k) {
      if (k % 5 == 0) lv = constant ? 1.0 : d(gen);
      u[k] = lv;
    }
    const auto y = signal::filter(signal::TransferFunction({0.5}, {1.0, -0.9}), u);
    std::ostringstream os;
    os.precision(17);
    os << "t,u,y\n";
    for (std::size_t k = 0; k < u.size(); ++k) {
      os << 0.01 * static_cast<double>(k) << "," << u[k] << ",";
      if (nan && k == 42) os << "nan";
      else os << y[k];
      os << "\n";
    }
    return write("data.csv", os.str());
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
  EXPECT_THAT(j, HasSubstr("\"status\": \"ok\""));
  // 0.72 to rounding: JSON numbers read back exactly, and their last digits depend on the kernels'
  // summation order.
  const auto at = j.find("\"rho\": ");
  ASSERT_NE(at, std::string::npos) << j;
  EXPECT_NEAR(std::stod(j.substr(at + 7)), 0.72, 1e-12) << j;
  EXPECT_THAT(j, HasSubstr("\"samples_used\": 1000"));
  EXPECT_THAT(j, HasSubstr("\"rank\": 2"));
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
  EXPECT_THAT(out_.str(), HasSubstr("\"diverged\": false"));
  EXPECT_THAT(out_.str(), HasSubstr("\"j_mr\": "));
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

TEST_F(CliTest, HelpAndBadFlags) {
  EXPECT_EQ(run({"--help"}), kExitOk);
  EXPECT_THAT(out_.str(), HasSubstr("usage: sintonia design"));
  EXPECT_EQ(run({"--bogus"}), kExitUsage);
  EXPECT_EQ(run({"--help"}, true), kExitOk);
  EXPECT_THAT(out_.str(), HasSubstr("usage: sintonia evaluate"));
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
