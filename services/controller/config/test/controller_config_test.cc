// The controller's fleet-file sections: what they refuse, with file, line and key.
#include <gtest/gtest.h>

#include "sintonia/controller/controller_config.h"

namespace sintonia::controller {
namespace {

using fleet::ConfigError;
using fleet::parse_fleet_text;

// Accepted though suspicious before: an empty allowed_requesters (anyone, by accident) and
// non-positive experiment bounds. `*` says anyone on purpose.
TEST(ControllerConfig, AnEmptyRequesterListAndNonPositiveExperimentBoundsAreRefused) {
  const std::string loop = "[asset q]\nlevels = rate\n[loop q rate]\nstructure = p\nts_s = 0.01\ngains = kp\n"
                           "initial = 0.1\nmin = 0\nmax = 1\n";
  const auto error = [&](const std::string& extra) -> std::string {
    try {
      controller_assets_from(parse_fleet_text(loop + extra, "f.conf"));
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_EQ(error("allowed_requesters =\n"),
            "f.conf:10: [loop q rate] allowed_requesters: is empty: list the requesters, or write * for anyone");
  EXPECT_EQ(error("experiment_max_amplitude = -1\n"), "f.conf:10: [loop q rate] experiment_max_amplitude: must be > 0");
  EXPECT_EQ(error("experiment_max_duration_s = 0\n"), "f.conf:10: [loop q rate] experiment_max_duration_s: must be > 0");
  const auto anyone = controller_assets_from(parse_fleet_text(loop + "allowed_requesters = *\n", "f.conf"));
  EXPECT_TRUE(anyone.at(0).levels.at(0).hosted.allowed_requesters.empty());
  const auto two = controller_assets_from(parse_fleet_text(loop + "allowed_requesters = a b\n", "f.conf"));
  EXPECT_EQ(two.at(0).levels.at(0).hosted.allowed_requesters, (std::vector<std::string>{"a", "b"}));
}

}  // namespace
}  // namespace sintonia::controller
