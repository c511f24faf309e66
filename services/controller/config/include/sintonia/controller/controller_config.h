#pragma once
// The controller's sections of a fleet file, [asset <asset>] and [loop <asset> <loop>], as the
// assets a controller node hosts (format in deploy/fleet/README.md). Transport-free: the tuner
// reads the same sections to know each loop's declaration.
#include <cstdint>
#include <string>
#include <vector>

#include "sintonia/controller/loop_host.h"
#include "sintonia/controller/quad_roll_host.h"
#include "sintonia/fleet/fleet_file.h"
#include "sintonia/wire/types.h"

namespace sintonia::controller {

// r(k) of an asset's outermost level, k = plant step, t = k·ts_s of that level:
//   constant: offset;  square: offset + amplitude·(+1 for the first half period, −1 after);
//   sine: offset + amplitude·sin(2π t / period_s).
struct ReferenceConfig {
  enum class Kind { kConstant, kSquare, kSine } kind = Kind::kConstant;
  double offset = 0.0;
  double amplitude = 0.0;
  double period_s = 1.0;  // > 0
  double value(std::int64_t k, double ts_s) const noexcept;
};

struct LevelConfig {
  std::string loop_id;        // wire loop id (unique within the asset)
  HostedLoopConfig hosted;    // spec.loop_id = core_loop_id(asset, loop_id)
  int measure_index = 0;      // index into PlantOutput.y of this level's measurement
  int schedule_index = -1;    // index into y of the scheduling signal (lpv_pid), −1: none
};

struct AssetConfig {
  std::string asset_id;
  ReferenceConfig reference;
  std::vector<LevelConfig> levels;  // outermost first; each level's control is the next's reference
  // Quadcopter roll cascade (`cascade = quad_roll`): levels are velocity, angle, rate, switched by
  // the flight mode (QuadRollHost); the reference drives the level the mode names.
  bool quad_roll = false;
  FlightMode initial_mode = FlightMode::kPosition;
  int control_input = 0;            // index into Actuation.u driven by the innermost control
  int num_inputs = 1;               // length of Actuation.u (other inputs are 0)
  int load_input = -1;              // index into Actuation.u of the load current an experiment's
                                    // load step draws (UPS: i_dist_a); −1: no load steps
  int load_measure = 0;             // index into PlantOutput.y of the voltage the load sees
  int batch = 100;                  // samples per SampleBatch, 1..10000
};

// The [asset <asset>] and [loop <asset> <loop>] sections (format in deploy/fleet/README.md).
// Every loop is validated here (its spec and initial gains). Throws fleet::ConfigError naming
// the file, line and key.
std::vector<AssetConfig> controller_assets_from(const fleet::FleetFile& file);

}  // namespace sintonia::controller
