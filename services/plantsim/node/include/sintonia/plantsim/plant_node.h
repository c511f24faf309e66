#pragma once
// The plantsim daemon's node: hosts many plant instances (one per asset id) over the transport.
// Thin shell: Actuation → core (LockstepStepper / Plant::advance) → PlantOutput.
//
// Clocks:
//   lockstep  simulated time: y(k) is published, and step k+1 happens inside the Actuation
//             callback when the actuation tagged k arrives (no thread hop). Deterministic; as fast
//             as the loop allows. When no actuation arrives for `republish_ms`, y(k) is published
//             again (a lost sample never deadlocks the loop; the controller answers a repeated
//             step without stepping its loops again).
//   realtime  wall time: one thread per plant ticks at the plant's own Ts (RealTimeSchedule,
//             skip policy); each tick applies the latest actuation, advances and publishes. It
//             counts missed deadlines and late actuations (the actuation for k−1 not there at k).
#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "sintonia/fleet/fleet_file.h"
#include "sintonia/plantsim/lockstep_stepper.h"
#include "sintonia/plantsim/plant_host.h"
#include "sintonia/plantsim/real_time_schedule.h"
#include "sintonia/transport/typed.h"

namespace sintonia::plantsim {

enum class ClockMode { kLockstep, kRealtime };
// "lockstep" | "realtime"; throws std::invalid_argument naming "--clock" otherwise.
ClockMode parse_clock(const std::string& name);

struct PlantNodeOptions {
  ClockMode clock = ClockMode::kLockstep;
  std::int64_t steps = -1;        // lockstep: each plant stops after publishing y(steps); < 0: no limit
  int republish_ms = 100;         // lockstep: republish y(k) after this long without its actuation
  double duration_s = 0.0;        // realtime: each plant stops after this long; 0: until stop()
};

// The [plant <asset>] sections of a fleet file: `kind = quadcopter|ups|lpv|cstr`, every other key
// is a parameter of that kind (plant_host.h). Throws fleet::ConfigError naming file, line and key
// (an unknown parameter or a bad value included: the plant is built here to check it), or when
// the file has no plant section.
std::vector<PlantSpec> plant_specs_from(const fleet::FleetFile& file);

struct PlantReport {
  std::string asset_id;
  std::int64_t steps = 0;           // steps advanced
  bool finished = false;
  double elapsed_s = 0.0;           // lockstep: from y(1)'s publication to the last step
  double steps_per_s = 0.0;
  double step_p50_us = 0.0;         // lockstep: y(k) published → u(k) received, over k ≥ 100
  double step_p99_us = 0.0;
  std::int64_t republished = 0;
  LockstepCounters lockstep;
  RealTimeCounters realtime;
  std::int64_t late_actuations = 0;  // realtime
};

class PlantNode {
 public:
  // Builds every plant (all or none; std::invalid_argument naming the plant on failure) and
  // creates the topics. Nothing is published before start().
  PlantNode(transport::Transport& transport, const std::vector<PlantSpec>& specs, PlantNodeOptions options);
  ~PlantNode();
  PlantNode(const PlantNode&) = delete;
  PlantNode& operator=(const PlantNode&) = delete;

  // Starts the supervisor thread (lockstep: it publishes y(0) once a controller is matched, and
  // republishes) or the real-time threads.
  void start();
  // True when every plant has finished (lockstep with a step limit; realtime with a duration).
  bool done() const;
  void stop();  // joins the threads; idempotent
  std::vector<PlantReport> reports() const;
  std::int64_t total_steps() const;

 private:
  struct Instance;
  void on_actuation(const wire::Actuation& a);
  void supervise();
  void run_realtime(Instance& inst);

  PlantNodeOptions options_;
  PlantHost host_;
  std::vector<std::unique_ptr<Instance>> instances_;
  std::map<std::string, Instance*, std::less<>> by_asset_;
  transport::Writer<wire::PlantOutput> output_;
  std::unique_ptr<transport::Subscription<wire::Actuation>> actuation_;
  std::atomic<bool> stop_{false};
  std::atomic<std::int64_t> unknown_assets_{0};
  std::vector<std::thread> threads_;
};

// One line: "PLANT <asset> clock=lockstep steps=N finished=1 elapsed_s=… steps_per_s=…
// step_p50_us=… step_p99_us=… republished=…" (realtime: ticks, missed, miss_rate, late, …).
std::string format_report(const PlantReport& r, ClockMode clock);

}  // namespace sintonia::plantsim
