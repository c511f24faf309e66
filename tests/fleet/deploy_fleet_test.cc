// The deploy fleet file, read by both daemons' section parsers (plantsim's and the controller's).
#include <gtest/gtest.h>

#include "sintonia/controller/controller_config.h"
#include "sintonia/fleet/fleet_file.h"
#include "sintonia/plantsim/plant_node.h"

namespace sintonia::fleet {
namespace {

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
  EXPECT_EQ(assets[1].levels[1].hosted.spec.controller_class, controller::ControllerClass::CTRL_FEEDBACK_GAIN);
  EXPECT_EQ(assets[1].num_inputs, 2);
}

}  // namespace
}  // namespace sintonia::fleet
