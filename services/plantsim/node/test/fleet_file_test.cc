// The fleet file format: tokenising, error messages naming file, line and key, and the deploy
// file read by both daemons' section parsers.
#include <gtest/gtest.h>

#include "sintonia/controller/controller_node.h"
#include "sintonia/fleet/fleet_file.h"
#include "sintonia/plantsim/plant_node.h"

namespace sintonia::fleet {
namespace {

std::string error_of(const std::string& text) {
  try {
    parse_fleet_text(text, "f.conf");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(FleetFile, ReadsSectionsKeysAndComments) {
  const FleetFile f = parse_fleet_text("# top\n[plant q]\nkind = quadcopter  # c\nts_s=0.01\n\n[loop q rate]\ngains = a b\n", "f.conf");
  ASSERT_EQ(f.sections.size(), 2u);
  EXPECT_EQ(f.sections[0].title(), "[plant q]");
  EXPECT_EQ(f.sections[0].text("kind"), "quadcopter");
  EXPECT_DOUBLE_EQ(f.sections[0].number("ts_s"), 0.01);
  EXPECT_EQ(f.sections[1].ids(), (std::vector<std::string>{"q", "rate"}));
  EXPECT_EQ(f.sections[1].words("gains"), (std::vector<std::string>{"a", "b"}));
}

TEST(FleetFile, ErrorsNameTheFileLineAndKey) {
  EXPECT_EQ(error_of("[plant q]\nkind\n"), "f.conf:2: expected 'key = value' or '[type id]' (got \"kind\")");
  EXPECT_EQ(error_of("kind = x\n"), "f.conf:1: a setting before the first [section]");
  EXPECT_EQ(error_of("[plant]\n"), "f.conf:1: a section header needs a type and an id, e.g. [plant quad-1]");
  EXPECT_EQ(error_of("[plant q]\na = 1\na = 2\n"), "f.conf:3: [plant q] a: given twice");
  const FleetFile f = parse_fleet_text("[asset q]\nbatch = 1.5\nx = nan\nextra = 1\n", "f.conf");
  const Section& s = f.sections[0];
  try {
    s.integer_or("batch", 100, 1, 10000);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "f.conf:2: [asset q] batch: must be an integer in [1, 10000] (got 1.5)");
  }
  EXPECT_THROW(s.number("x"), ConfigError);
  EXPECT_THROW(s.text("missing"), ConfigError);
  try {
    s.reject_unused();
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "f.conf:4: [asset q] extra: unknown key in a asset section");
  }
}

// Accepted though suspicious before: an empty allowed_requesters (anyone, by accident) and
// non-positive experiment bounds. `*` says anyone on purpose.
TEST(FleetFile, AnEmptyRequesterListAndNonPositiveExperimentBoundsAreRefused) {
  const std::string loop = "[asset q]\nlevels = rate\n[loop q rate]\nstructure = p\nts_s = 0.01\ngains = kp\n"
                           "initial = 0.1\nmin = 0\nmax = 1\n";
  const auto error = [&](const std::string& extra) -> std::string {
    try {
      controller::controller_assets_from(parse_fleet_text(loop + extra, "f.conf"));
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_EQ(error("allowed_requesters =\n"),
            "f.conf:10: [loop q rate] allowed_requesters: is empty: list the requesters, or write * for anyone");
  EXPECT_EQ(error("experiment_max_amplitude = -1\n"), "f.conf:10: [loop q rate] experiment_max_amplitude: must be > 0");
  EXPECT_EQ(error("experiment_max_duration_s = 0\n"), "f.conf:10: [loop q rate] experiment_max_duration_s: must be > 0");
  const auto anyone = controller::controller_assets_from(parse_fleet_text(loop + "allowed_requesters = *\n", "f.conf"));
  EXPECT_TRUE(anyone.at(0).levels.at(0).hosted.allowed_requesters.empty());
  const auto two = controller::controller_assets_from(parse_fleet_text(loop + "allowed_requesters = a b\n", "f.conf"));
  EXPECT_EQ(two.at(0).levels.at(0).hosted.allowed_requesters, (std::vector<std::string>{"a", "b"}));
}

TEST(FleetFile, TheDeployFleetHostsAQuadcopterAUpsAndACstr) {
  const FleetFile f = read_fleet_file(SINTONIA_FLEET_CONF);
  const auto plants = plantsim::plant_specs_from(f);
  ASSERT_EQ(plants.size(), 3u);
  EXPECT_EQ(plants[0].kind, "quadcopter");
  EXPECT_EQ(plants[1].kind, "ups");
  EXPECT_EQ(plants[2].kind, "cstr");
  const auto assets = controller::controller_assets_from(f);
  ASSERT_EQ(assets.size(), 3u);
  ASSERT_EQ(assets[0].levels.size(), 3u);  // velocity <- angle <- rate, outermost first
  EXPECT_EQ(assets[0].levels[0].hosted.spec.loop_id, "quad-1.velocity");
  EXPECT_EQ(assets[0].levels[2].hosted.spec.loop_id, "quad-1.rate");
  ASSERT_EQ(assets[1].levels.size(), 2u);
  EXPECT_EQ(assets[1].levels[1].hosted.spec.structure, controller::Structure::kFeedbackGain);
  EXPECT_EQ(assets[1].num_inputs, 2);
}

}  // namespace
}  // namespace sintonia::fleet
