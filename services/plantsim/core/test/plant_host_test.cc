#include "sintonia/plantsim/plant_host.h"

#include <cmath>
#include <stdexcept>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "sintonia/plantsim/cstr.h"
#include "sintonia/plantsim/lpv_plant.h"
#include "sintonia/plantsim/quad_roll_axis.h"
#include "sintonia/plantsim/ups_inverter.h"

namespace sintonia::plantsim {
namespace {

using ::testing::HasSubstr;

std::string error_of(const PlantSpec& spec) {
  PlantHost host;
  try {
    host.add(spec);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(PlantHost, BuildsEveryKindWithTheThesisDefaults) {
  PlantHost host;
  host.add({"quad-1", "plant", "quadcopter", {}});
  host.add({"ups-1", "plant", "ups", {}});
  host.add({"lpv-1", "plant", "lpv", {}});
  host.add({"cstr-1", "plant", "cstr", {}});
  EXPECT_EQ(host.size(), 4u);
  EXPECT_DOUBLE_EQ(host.find("quad-1", "plant")->ts_s(), 0.0041);
  EXPECT_DOUBLE_EQ(host.find("ups-1", "plant")->ts_s(), 1.0 / 21600.0);
  EXPECT_DOUBLE_EQ(host.find("lpv-1", "plant")->ts_s(), 0.2);
  EXPECT_DOUBLE_EQ(host.find("cstr-1", "plant")->ts_s(), 0.1);
  EXPECT_EQ(host.find("quad-1", "plant")->output_names()[0], "rate_rad_s");
  EXPECT_EQ(host.kind_of("ups-1", "plant"), "ups");
  EXPECT_EQ(host.find("quad-1", "other"), nullptr);
  ASSERT_EQ(host.keys().size(), 4u);
  EXPECT_EQ(host.keys()[0].asset_id, "cstr-1");
  EXPECT_TRUE(host.remove("cstr-1", "plant"));
  EXPECT_FALSE(host.remove("cstr-1", "plant"));
}

TEST(PlantHost, ParametersReachThePlant) {
  PlantHost host;
  auto& q = dynamic_cast<QuadRollAxis&>(host.add(
      {"q", "p", "quadcopter", {{"t_m_s", 0.02}, {"noise_seed", 77}, {"filter_cutoff_hz", 10}}}));
  EXPECT_EQ(q.params().t_m_s, 0.02);
  EXPECT_EQ(q.params().noise_seed, 77u);
  EXPECT_EQ(q.params().filter_cutoff_hz, 10.0);
  auto& c = dynamic_cast<Cstr&>(host.add({"c", "p", "cstr", {{"substeps", 80}}}));
  EXPECT_EQ(c.params().substeps, 80);
}

TEST(PlantHost, UpsLoadStepParametersBuildTheSchedule) {
  PlantHost host;
  auto& u = dynamic_cast<UpsInverter&>(host.add(
      {"u", "p", "ups", {{"load_step_at_s", 0.030}, {"load_restore_at_s", 0.060}}}));
  const auto& steps = u.params().load.steps();
  ASSERT_EQ(steps.size(), 2u);
  EXPECT_EQ(steps[0].sample, 648);
  EXPECT_EQ(steps[0].admittance_s, 0.2);
  EXPECT_EQ(steps[1].sample, 1296);
  EXPECT_EQ(steps[1].admittance_s, 0.0);
  EXPECT_THAT(error_of({"u", "p", "ups", {{"load_restore_at_s", 0.06}}}),
              HasSubstr("load_restore_at_s needs load_step_at_s"));
  EXPECT_THAT(error_of({"u", "p", "ups", {{"load_step_at_s", 0.06}, {"load_restore_at_s", 0.03}}}),
              HasSubstr("load_step_at_s must be < load_restore_at_s"));
}

TEST(PlantHost, LpvProfileParametersSwitchToProfileMode) {
  PlantHost host;
  auto& l = dynamic_cast<LpvPlant&>(host.add({"l", "p", "lpv", {{"p_profile_period_s", 80}}}));
  ASSERT_TRUE(l.params().p_profile.has_value());
  EXPECT_EQ(l.params().p_profile->period_s(), 80.0);
  EXPECT_EQ(l.params().p_profile->lo(), 0.4);
  auto& m = dynamic_cast<LpvPlant&>(host.add({"m", "p", "lpv", {}}));
  EXPECT_FALSE(m.params().p_profile.has_value());
}

TEST(PlantHost, ErrorsNameTheKindTheParameterAndTheRange) {
  EXPECT_THAT(error_of({"a", "p", "boat", {}}),
              HasSubstr("plant a/p: kind must be one of cstr, lpv, quadcopter, ups (got \"boat\")"));
  EXPECT_THAT(error_of({"a", "p", "quadcopter", {{"mass_kg", 1.0}}}),
              HasSubstr("unknown parameter \"mass_kg\" for kind quadcopter; allowed: "));
  EXPECT_THAT(error_of({"a", "p", "quadcopter", {{"ts_s", -1.0}}}),
              HasSubstr("plant a/p: ts_s must be finite and > 0 (got -1)"));
  EXPECT_THAT(error_of({"a", "p", "ups", {{"l_f_h", -1e-3}}}), HasSubstr("l_f_h"));
  EXPECT_THAT(error_of({"a", "p", "ups", {{"c_f_f", std::nan("")}}}), HasSubstr("c_f_f"));
  EXPECT_THAT(error_of({"a", "p", "quadcopter", {{"noise_seed", 1.5}}}),
              HasSubstr("noise_seed must be an integer in [0, 9007199254740992] (got 1.5)"));
  EXPECT_THAT(error_of({"a", "p", "lpv", {{"substeps", 0}}}), HasSubstr("substeps"));
  EXPECT_THAT(error_of({"a", "p", "cstr", {{"u_min", -1}}}), HasSubstr("u_min"));
  EXPECT_THAT(error_of({"", "p", "cstr", {}}), HasSubstr("asset_id must be non-empty"));
  EXPECT_THAT(error_of({"a", "p", "lpv", {{"p_profile_period_s", -80}}}),
              HasSubstr("p_profile_period_s must be finite and > 0 (got -80)"));
  EXPECT_THAT(error_of({"a", "p", "lpv", {{"p_profile_lo", 2.0}}}),
              HasSubstr("p_profile_lo must be <= p_profile_hi (got 2 > 1.6)"));
  EXPECT_THAT(error_of({"a", "p", "ups", {{"load_step_at_s", 0.03}, {"load_step_admittance_s", -1}}}),
              HasSubstr("load_step_admittance_s must be finite and >= 0 (got -1)"));
  EXPECT_THAT(error_of({"a", "p", "ups", {{"load_admittance_s", std::nan("")}}}),
              HasSubstr("load_admittance_s"));
}

TEST(PlantHost, DuplicateKeysAreRejectedAndAddAllIsAllOrNothing) {
  PlantHost host;
  host.add({"a", "p", "cstr", {}});
  EXPECT_THAT([&] { host.add({"a", "p", "lpv", {}}); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("plant a/p already exists")));
  EXPECT_THROW(host.add_all({{"b", "p", "cstr", {}}, {"c", "p", "cstr", {{"ts_s", 0}}}}),
               std::invalid_argument);
  EXPECT_EQ(host.size(), 1u);
  EXPECT_THROW(host.add_all({{"b", "p", "cstr", {}}, {"a", "p", "cstr", {}}}), std::invalid_argument);
  EXPECT_EQ(host.size(), 1u);
  host.add_all({{"b", "p", "cstr", {}}, {"c", "p", "ups", {}}});
  EXPECT_EQ(host.size(), 3u);
}

TEST(PlantHost, ParameterNamesListTheAcceptedKeys) {
  const auto& names = parameter_names("ups");
  EXPECT_NE(std::find(names.begin(), names.end(), "load_step_at_s"), names.end());
  EXPECT_NE(std::find(names.begin(), names.end(), "l_f_h"), names.end());
  EXPECT_TRUE(std::is_sorted(names.begin(), names.end()));
  EXPECT_THROW(parameter_names("boat"), std::invalid_argument);
}

}  // namespace
}  // namespace sintonia::plantsim

#include "sintonia/plantsim/lockstep_stepper.h"

namespace sintonia::plantsim {
namespace {

TEST(PlantHost, HostedPlantsInLockstepAreIndependentOfEachOther) {
  // Three noisy instances of one kind plus one of another, stepped in an interleaved order with
  // different commands: each must follow exactly the trajectory it has when run alone.
  const ParamMap noisy{{"noise_rate_rad_s", 0.01}, {"filter_cutoff_hz", 10}, {"noise_seed", 5}};
  PlantHost host;
  host.add_all({{"q1", "plant", "quadcopter", noisy},
                {"q2", "plant", "quadcopter", noisy},
                {"q3", "plant", "quadcopter", {{"noise_seed", 6}, {"noise_rate_rad_s", 0.01}}},
                {"c1", "plant", "cstr", {}}});
  std::map<std::string, std::vector<double>> seen;
  std::vector<std::unique_ptr<LockstepStepper>> steppers;
  for (const auto& key : host.keys()) {
    steppers.push_back(std::make_unique<LockstepStepper>(
        *host.find(key.asset_id, key.plant_id),
        [&seen, id = key.asset_id](std::int64_t, std::int64_t, std::span<const double> y) {
          seen[id].push_back(y[0]);
        }));
    steppers.back()->start();
  }
  // keys() is sorted: c1, q1, q2, q3
  for (std::int64_t k = 0; k < 200; ++k) {
    for (std::size_t i = steppers.size(); i-- > 0;) {
      const double constant[4] = {0.0, 0.3, 0.6, 0.9};
      const double u[1] = {i == 0 ? 1.0 + 0.5 * std::sin(0.1 * k) : constant[i]};
      ASSERT_EQ(steppers[i]->on_actuation(k, u), ActuationStatus::kAdvanced);
    }
  }
  auto alone = [](const ParamMap& params, const char* kind, auto command) {
    auto plant = make_plant(kind, params);
    std::vector<double> ys;
    double y[3];
    for (std::int64_t k = 0; k <= 200; ++k) {
      plant->outputs(std::span<double>(y, plant->num_outputs()));
      ys.push_back(y[0]);
      const double u[1] = {command(k)};
      plant->advance(u);
    }
    return ys;
  };
  EXPECT_EQ(seen["q1"], alone(noisy, "quadcopter", [](std::int64_t) { return 0.3; }));
  EXPECT_EQ(seen["q2"], alone(noisy, "quadcopter", [](std::int64_t) { return 0.6; }));
  EXPECT_EQ(seen["q3"], alone({{"noise_seed", 6}, {"noise_rate_rad_s", 0.01}}, "quadcopter",
                              [](std::int64_t) { return 0.9; }));
  EXPECT_EQ(seen["c1"], alone({}, "cstr", [](std::int64_t k) { return 1.0 + 0.5 * std::sin(0.1 * k); }));
  EXPECT_NE(seen["q1"], seen["q2"]);  // same seed, different commands
}

}  // namespace
}  // namespace sintonia::plantsim
