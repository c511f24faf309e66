// Closed loops of plantsim and controller as separate processes over DDS (each vendor, and mixed),
// in lockstep, checked sample for sample against the pure in-process simulation of the same cores
// built from the same fleet file (deploy/fleet/fleet.conf: quadcopter cascade, UPS, CSTR).
#include <gtest/gtest.h>

#include "harness.h"
#include "sintonia/controller/controller_node.h"
#include "sintonia/plantsim/plant_node.h"

namespace sintonia::testing::loops {
namespace {

namespace sc = sintonia::controller;
namespace ps = sintonia::plantsim;

constexpr std::int64_t kSteps = 3000;

// The in-process twin: the same plant and loop cores, stepped in one thread.
std::map<std::string, LevelTrace> simulate(const std::string& config, std::int64_t steps) {
  const auto file = fleet::read_fleet_file(config);
  const auto plants = ps::plant_specs_from(file);
  const auto assets = sc::controller_assets_from(file);
  std::map<std::string, LevelTrace> out;
  for (const auto& a : assets) {
    const ps::PlantSpec* spec = nullptr;
    for (const auto& p : plants) {
      if (p.asset_id == a.asset_id) spec = &p;
    }
    if (!spec) continue;
    auto plant = ps::make_plant(spec->kind, spec->params);
    std::vector<std::unique_ptr<sc::LoopHost>> levels;
    for (const auto& l : a.levels) levels.push_back(std::make_unique<sc::LoopHost>(l.hosted, nullptr));
    std::vector<double> y(plant->num_outputs()), u(static_cast<std::size_t>(a.num_inputs), 0.0);
    for (std::int64_t k = 0; k <= steps; ++k) {
      plant->outputs(y);
      double r = a.reference.value(k, levels.front()->spec().ts_s);
      for (std::size_t i = 0; i < levels.size(); ++i) {
        const auto& lc = a.levels[i];
        const double p = lc.schedule_index >= 0 ? y[static_cast<std::size_t>(lc.schedule_index)] : 0.0;
        const sc::LoopStep s = levels[i]->step(r, y[static_cast<std::size_t>(lc.measure_index)], p);
        LevelTrace& t = out[a.asset_id + "/" + lc.loop_id];
        t.reference.push_back(s.reference);
        t.measurement.push_back(s.measurement);
        t.control.push_back(s.control);
        t.version.push_back(s.version);
        t.step.push_back(k);
        t.present.push_back(true);
        r = s.control;
      }
      std::fill(u.begin(), u.end(), 0.0);
      u[static_cast<std::size_t>(a.control_input)] = r;
      if (k < steps) plant->advance(u);
    }
  }
  return out;
}

void run_match(const std::string& plant_vendor, const std::string& controller_vendor) {
  Fleet fleet;
  fleet.config_path = SINTONIA_FLEET_CONF;
  auto observer = fleet.participant(controller_vendor);
  SampleRecorder recorder(*observer);
  auto controller = fleet.controller(controller_vendor);
  ASSERT_TRUE(wait_for_output(*controller, "READY", 30s)) << controller->err();
  ASSERT_TRUE(recorder.wait_for_writer(30s));
  ASSERT_TRUE(wait_for_sample_readers(*observer, 1, 30s)) << controller->err();
  auto plantsim = fleet.plantsim(plant_vendor, {"--steps", std::to_string(kSteps)});
  const auto rc = plantsim->wait(120s);
  ASSERT_TRUE(rc.has_value()) << "plantsim did not finish:\n" << plantsim->out() << plantsim->err();
  ASSERT_EQ(*rc, 0) << plantsim->err();
  EXPECT_EQ(controller->stop(), 0) << controller->err();  // flushes the last partial batches
  // Not one batch dropped on the controller's side (queue full, or not acknowledged at stop).
  EXPECT_NE(controller->out().find(" failed_writes=0 "), std::string::npos) << controller->out() << controller->err();
  const auto want = simulate(fleet.config_path, kSteps);
  ASSERT_EQ(want.size(), 6u);  // quad velocity/angle/rate, ups voltage/current, cstr concentration
  st::wait_until([&] {
    for (const auto& [key, t] : want) {
      if (recorder.samples(key) != t.size()) return false;
    }
    return true;
  }, 10s);
  const auto got = recorder.traces();
  for (const auto& [key, t] : want) {
    ASSERT_TRUE(got.count(key)) << "no samples of " << key;
    expect_same_trace(key, got.at(key), t);
  }
  // Every plant ran the full run in lockstep.
  for (const char* asset : {"quad-1", "ups-1", "cstr-1"}) {
    EXPECT_NE(plantsim->out().find(std::string("PLANT ") + asset + " clock=lockstep steps=" + std::to_string(kSteps) +
                                   " finished=1"),
              std::string::npos)
        << plantsim->out();
  }
}

TEST(LockstepMatch, Fast) { run_match("fast", "fast"); }
TEST(LockstepMatch, Cyclone) { run_match("cyclone", "cyclone"); }
TEST(LockstepMatch, InteropFastPlantCycloneController) { run_match("fast", "cyclone"); }
TEST(LockstepMatch, InteropCyclonePlantFastController) { run_match("cyclone", "fast"); }

}  // namespace
}  // namespace sintonia::testing::loops
