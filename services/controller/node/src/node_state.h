#pragma once
// What the controller node's files share: a hosted level and an asset as the node keeps them, and
// the node's clocks and limits. Private to the node.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "sintonia/controller/controller_node.h"
#include "sintonia/text/wall_clock.h"

namespace sintonia::controller::node_detail {

using text::mono_ns;
using text::wall_ns;

inline constexpr std::int64_t kActiveWindowNs = 1'000'000'000;  // an asset stepped this recently is "running"
inline constexpr std::size_t kMaxQueuedBatches = 100000;
inline constexpr std::chrono::seconds kDrainOnStop{3};  // SIGTERM stops the daemon within 5 s
inline constexpr std::int64_t kApplyTimeoutNs = 5'000'000'000;
// An experiment's start waits for its loop to take it at a sample boundary: several threads wait,
// so that the starts of many loops (a fleet tuned at once) overlap instead of queueing.
inline constexpr std::size_t kExperimentWorkers = 8;
// GainState carries the last kPublishedHistory committed versions: a state sample must not grow
// with every commit of a long-lived loop. The durable store keeps the complete history.
inline constexpr std::size_t kPublishedHistory = 64;

}  // namespace sintonia::controller::node_detail

namespace sintonia::controller {

struct ControllerNode::Level {
  LevelConfig config;
  std::unique_ptr<LoopHost> host;
  wire::SampleBatch batch;
  std::uint64_t next_seq = 0;
  ExperimentState last_experiment = ExperimentState::kIdle;
  std::string pending_experiment_id;  // set by the experiments worker under the asset mutex
  std::atomic<std::uint64_t> applied_version{0};
  std::atomic<std::int64_t> applied_step{-1};     // plant step from which applied_version runs
  std::atomic<std::int64_t> experiment_start{-1}; // plant step of the last experiment start
  std::atomic<std::uint64_t> experiment_serial{0};
  int depth = -1;  // quad_roll: 0 rate, 1 angle, 2 velocity (mode_runs); −1 in a plain chain
  std::atomic<bool> state_dirty{false};  // applied_step changed outside a gain command: GainState to publish
  bool aborted_by_plant_restart = false;  // its next recorded step reports the experiment aborted
};

struct ControllerNode::Asset {
  AssetConfig config;
  std::vector<std::unique_ptr<Level>> levels;
  std::mutex mutex;  // loop side of this asset (the listener may run on more than one thread)
  std::int64_t last_step = -1;
  std::int64_t step_offset = 0;  // plant step of core step 0
  bool started = false;
  wire::Actuation actuation;
  std::atomic<std::int64_t> last_step_ns{0};
  std::atomic<std::int64_t> steps{0}, repeats{0};
  std::unique_ptr<QuadRollHost> quad;  // quad_roll assets only
  std::atomic<bool> mode_dirty{false};  // the loop started or switched: ModeState to publish
};

}  // namespace sintonia::controller
