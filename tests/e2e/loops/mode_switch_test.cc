// Flight-mode switches of the quadcopter cascade over real DDS, in lockstep: plantsim and
// controller as separate processes, the mode switched position → stabilized → rate → position
// mid-run through the mode service, and every level's recorded samples checked sample for sample
// against the pure in-process QuadRollCascade switched at the replies' effective steps. Bad mode
// requests are refused with a reason and change nothing.
#include <gtest/gtest.h>

#include <thread>

#include "harness.h"
#include "sintonia/controller/cascade.h"
#include "sintonia/controller/controller_node.h"
#include "sintonia/controller/gain_book.h"
#include "sintonia/plantsim/plant_node.h"

namespace sintonia::testing::loops {
namespace {

namespace sc = sintonia::controller;
namespace ps = sintonia::plantsim;

// The demo quadcopter (deploy/fleet/fleet.conf) on a gentler square reference, and a CSTR: an
// asset without flight modes.
constexpr const char* kConfig = R"([plant quad-1]
kind = quadcopter
ts_s = 0.0041
u_min = -1
u_max = 1

[plant cstr-1]
kind = cstr
ts_s = 0.1

[asset quad-1]
levels = velocity angle rate
cascade = quad_roll
mode = position
reference = square
reference_amplitude = 0.1
reference_period_s = 4
batch = 100

[loop quad-1 velocity]
allowed_requesters = loops-test operator
structure = pi
ts_s = 0.0041
gains = rho varrho
initial = 0.2361 0.001273
min = 0 0
max = 2 0.1
u_min = -0.5
u_max = 0.5
measure = 2

[loop quad-1 angle]
allowed_requesters = loops-test operator
structure = p
ts_s = 0.0041
gains = kp
initial = 5.1049
min = 0
max = 20
u_min = -10
u_max = 10
measure = 1

[loop quad-1 rate]
allowed_requesters = loops-test operator
structure = p
ts_s = 0.0041
gains = kp
initial = 0.0897
min = 0
max = 1
u_min = -1
u_max = 1
measure = 0

[asset cstr-1]
levels = concentration
reference = constant
reference_offset = 0.25

[loop cstr-1 concentration]
structure = pi
ts_s = 0.1
gains = rho varrho
initial = 0.5 0.2
min = -10 -10
max = 10 10
u_min = 0
u_max = 5
measure = 0
)";

struct Switch {
  std::int64_t from;  // plant step from which the mode runs
  sc::FlightMode mode;
};

// The in-process twin: the same plant and the pure cascade of the same cores, the mode switched
// at the given steps, `steps` samples.
std::map<std::string, LevelTrace> simulate(const std::string& config, const std::vector<Switch>& switches,
                                           std::size_t steps) {
  const auto file = fleet::read_fleet_file(config);
  const ps::PlantSpec* spec = nullptr;
  const auto plants = ps::plant_specs_from(file);
  for (const auto& p : plants) {
    if (p.asset_id == "quad-1") spec = &p;
  }
  const auto assets = sc::controller_assets_from(file);
  const sc::AssetConfig& a = assets.front();
  EXPECT_EQ(a.asset_id, "quad-1");
  const auto core = [&](std::size_t i) {
    sc::GainBook book(a.levels[i].hosted.spec, a.levels[i].hosted.initial_values);
    return sc::LoopCore(a.levels[i].hosted.spec, book.active());
  };
  sc::QuadRollCascade cascade(core(2), core(1), core(0));
  auto plant = ps::make_plant(spec->kind, spec->params);
  std::vector<double> y(plant->num_outputs()), u(1, 0.0);
  std::map<std::string, LevelTrace> out;
  const auto add = [&](const std::string& loop, const sc::LevelSignals& s, std::int64_t k) {
    LevelTrace& t = out["quad-1/" + loop];
    t.reference.push_back(s.reference);
    t.measurement.push_back(s.measurement);
    t.control.push_back(s.control);
    t.version.push_back(s.version);
    t.step.push_back(k);
    t.present.push_back(true);
    t.switched_off.push_back(!s.active);
  };
  const auto at = [&](std::size_t i) { return y[static_cast<std::size_t>(a.levels[i].measure_index)]; };
  sc::FlightMode mode = a.initial_mode;
  std::size_t next = 0;
  for (std::int64_t k = 0; k < static_cast<std::int64_t>(steps); ++k) {
    while (next < switches.size() && switches[next].from == k) mode = switches[next++].mode;
    plant->outputs(y);
    const double r = a.reference.value(k, a.levels.front().hosted.spec.ts_s);
    const sc::QuadRollStep s = cascade.step(mode, r, {at(2), at(1), at(0)});
    add("velocity", s.velocity, k);
    add("angle", s.angle, k);
    add("rate", s.rate, k);
    u[0] = s.motor_command;
    plant->advance(u);
  }
  return out;
}

using ModeClient = st::Requester<wire::ModeRequest, wire::ModeReply>;

wire::ModeRequest mode_request(const std::string& asset, wire::FlightMode mode) {
  wire::ModeRequest r;
  r.req.request_id = next_request_id();
  r.req.requester = "loops-test";
  r.asset_id = asset;
  r.mode = mode;
  return r;
}

// The latest ModeState per asset (transient-local: a late joiner sees the live mode).
class ModeWatch {
 public:
  explicit ModeWatch(st::Transport& t)
      : sub_(t, st::topics::mode_state(), [this](const wire::ModeState& m) {
          std::lock_guard lock(mutex_);
          latest_[m.asset_id] = m;
        }) {}
  std::optional<wire::ModeState> get(const std::string& asset) {
    std::lock_guard lock(mutex_);
    auto it = latest_.find(asset);
    if (it == latest_.end()) return std::nullopt;
    return it->second;
  }

 private:
  std::mutex mutex_;
  std::map<std::string, wire::ModeState> latest_;
  st::Subscription<wire::ModeState> sub_;
};

// Refused with `status` and a reason containing `why`; the quadcopter's live mode is unchanged.
void expect_refused(ModeClient& modes, ModeWatch& watch, const wire::ModeRequest& req, wire::ReplyStatus status,
                    const std::string& why) {
  const auto before = watch.get("quad-1");
  ASSERT_TRUE(before.has_value());
  const auto rep = modes.call(req, 10s);
  ASSERT_TRUE(rep.has_value()) << "no reply to the mode request for '" << req.asset_id << "'";
  EXPECT_EQ(rep->rep.status, status) << rep->rep.reason;
  EXPECT_NE(rep->rep.reason.find(why), std::string::npos) << rep->rep.reason;
  EXPECT_EQ(rep->effective_step, -1);
  std::this_thread::sleep_for(200ms);
  const auto after = watch.get("quad-1");
  ASSERT_TRUE(after.has_value());
  EXPECT_EQ(after->mode, before->mode);
  EXPECT_EQ(after->since_step, before->since_step);
}

void run_switches(const std::string& plant_vendor, const std::string& controller_vendor) {
  TempDir dir;
  Fleet fleet;
  fleet.config_path = dir.write("modes.conf", kConfig);
  auto observer = fleet.participant(controller_vendor);
  SampleRecorder recorder(*observer);
  ModeWatch watch(*observer);
  ModeClient modes(*observer, st::topics::kServiceMode);
  ExperimentClient experiments(*observer, st::topics::kServiceExperiments);
  auto controller = fleet.controller(controller_vendor);
  ASSERT_TRUE(wait_for_output(*controller, "READY", 30s)) << controller->err();
  ASSERT_TRUE(modes.wait_for_service(30s));
  ASSERT_TRUE(st::wait_until([&] { return watch.get("quad-1").has_value(); }, 10s));
  EXPECT_EQ(watch.get("quad-1")->mode, wire::FlightMode::MODE_POSITION);
  EXPECT_EQ(watch.get("quad-1")->since_step, -1);  // not stepped yet

  // Bad requests: refused with the reason, nothing changes.
  expect_refused(modes, watch, mode_request("quad-9", wire::FlightMode::MODE_RATE), wire::ReplyStatus::STATUS_NOT_FOUND,
                 "asset_id 'quad-9' is not hosted");
  expect_refused(modes, watch, mode_request("cstr-1", wire::FlightMode::MODE_RATE), wire::ReplyStatus::STATUS_REJECTED,
                 "asset 'cstr-1' has no flight modes");
  // Another participant, whose requests come under its own identity whatever they say.
  auto mallory = fleet.participant(controller_vendor, "mallory");
  ModeClient intruders(*mallory, st::topics::kServiceMode);
  ASSERT_TRUE(intruders.wait_for_service(30s));
  wire::ModeRequest intruder = mode_request("quad-1", wire::FlightMode::MODE_RATE);
  intruder.req.requester = "loops-test";  // an allowed name, written by mallory
  expect_refused(intruders, watch, intruder, wire::ReplyStatus::STATUS_UNAUTHORIZED,
                 "requester 'mallory' may not switch the flight mode of 'quad-1': not in allowed_requesters of loop");
  if (controller_vendor == "fast" && plant_vendor == "fast") {
    // An out-of-range enumerator (a newer or broken client): Cyclone drops such samples on
    // receipt, Fast delivers them, and the controller refuses them.
    expect_refused(modes, watch, mode_request("quad-1", static_cast<wire::FlightMode>(7)),
                   wire::ReplyStatus::STATUS_INVALID, "mode must be MODE_RATE, MODE_STABILIZED or MODE_POSITION (got 7)");
  }

  GainStateWatch gains(*observer);
  ASSERT_TRUE(st::wait_until([&] { return gains.get("quad-1/rate").has_value(); }, 10s));
  EXPECT_EQ(gains.get("quad-1/rate")->active_since_step, -1);  // not stepped yet
  ASSERT_TRUE(recorder.wait_for_writer(30s));
  ASSERT_TRUE(wait_for_sample_readers(*observer, 1, 30s));
  auto plantsim = fleet.plantsim(plant_vendor, {"--steps", "2000000"});
  // The initial set runs from the first step (0), and GainState says so once the loop runs.
  EXPECT_TRUE(st::wait_until([&] { return gains.get("quad-1/rate")->active_since_step == 0; }, 30s))
      << gains.get("quad-1/rate")->active_since_step;
  EXPECT_TRUE(st::wait_until([&] { return watch.get("quad-1")->since_step == 0; }, 30s));
  std::vector<Switch> switches;
  std::int64_t last = 0;
  for (const auto mode : {wire::FlightMode::MODE_STABILIZED, wire::FlightMode::MODE_RATE, wire::FlightMode::MODE_POSITION}) {
    // Let the current mode run for a while (the recorder sees batches of 100).
    ASSERT_TRUE(st::wait_until([&] { return recorder.samples("quad-1/rate") >= static_cast<std::size_t>(last) + 1500; }, 60s))
        << plantsim->err();
    const auto rep = modes.call(mode_request("quad-1", mode), 10s);
    ASSERT_TRUE(rep.has_value());
    ASSERT_EQ(rep->rep.status, wire::ReplyStatus::STATUS_OK) << rep->rep.reason;
    ASSERT_EQ(rep->mode, mode);
    ASSERT_GT(rep->effective_step, last);
    last = rep->effective_step;
    switches.push_back({last, static_cast<sc::FlightMode>(static_cast<int>(mode))});
    ASSERT_TRUE(st::wait_until([&] { return watch.get("quad-1")->since_step == last; }, 10s));
    EXPECT_EQ(watch.get("quad-1")->mode, mode);
    if (mode == wire::FlightMode::MODE_STABILIZED) {
      // The velocity level is not run: an experiment on it is refused (and changes nothing, as
      // the sample-for-sample comparison below shows).
      wire::ExperimentCommand cmd;
      cmd.req.request_id = next_request_id();
      cmd.req.requester = "loops-test";
      cmd.asset_id = "quad-1";
      cmd.loop_id = "velocity";
      cmd.experiment_id = "trial4";
      cmd.action = wire::ExperimentAction::EXPERIMENT_START;
      cmd.design.excitation = wire::ExcitationKind::EXC_PULSE_TRAIN_X5;
      cmd.design.amplitude = 0.3;
      const auto ack = experiments.call(cmd, 10s);
      ASSERT_TRUE(ack.has_value());
      EXPECT_EQ(ack->rep.status, wire::ReplyStatus::STATUS_REJECTED);
      EXPECT_EQ(ack->rep.reason, "loop 'velocity' of asset 'quad-1' is switched off in stabilized mode: it runs no experiment");
    }
  }
  ASSERT_TRUE(st::wait_until([&] { return recorder.samples("quad-1/rate") >= static_cast<std::size_t>(last) + 1500; }, 60s));
  EXPECT_EQ(plantsim->stop(), 0) << plantsim->err();
  EXPECT_EQ(controller->stop(), 0) << controller->err();  // flushes the last partial batches
  const std::size_t n = recorder.samples("quad-1/rate");
  st::wait_until([&] { return recorder.samples("quad-1/velocity") == n && recorder.samples("quad-1/angle") == n; }, 10s);
  const auto got = recorder.traces();
  const auto want = simulate(fleet.config_path, switches, n);
  for (const char* loop : {"velocity", "angle", "rate"}) {
    const std::string key = std::string("quad-1/") + loop;
    ASSERT_TRUE(got.count(key)) << "no samples of " << key;
    expect_same_trace(key, got.at(key), want.at(key));
    for (std::size_t k = 0; k < n; ++k) {
      ASSERT_EQ(got.at(key).switched_off[k], want.at(key).switched_off[k]) << key << " step " << k;
    }
  }
  // Stabilized ran the angle loop only from its own reference, rate mode neither outer level.
  const auto& vel = got.at("quad-1/velocity");
  const auto& ang = got.at("quad-1/angle");
  EXPECT_TRUE(vel.switched_off[static_cast<std::size_t>(switches[0].from)]);
  EXPECT_FALSE(ang.switched_off[static_cast<std::size_t>(switches[0].from)]);
  EXPECT_TRUE(ang.switched_off[static_cast<std::size_t>(switches[1].from)]);
  EXPECT_FALSE(vel.switched_off[static_cast<std::size_t>(switches[2].from)]);
}

TEST(ModeSwitchLockstep, Fast) { run_switches("fast", "fast"); }
TEST(ModeSwitchLockstep, Cyclone) { run_switches("cyclone", "cyclone"); }
TEST(ModeSwitchLockstep, InteropFastPlantCycloneController) { run_switches("fast", "cyclone"); }

}  // namespace
}  // namespace sintonia::testing::loops
