#pragma once
// The controller daemon's node: many assets, each a chain of loop levels (a cascade), over the
// transport. Thin shell over LoopHost (host/loop_host.h):
//
//   PlantOutput(asset, k, y) ──► [listener thread] r0 = reference(k); for each level, outermost
//       first: s = LoopHost::step(r, y[measure], y[schedule]); r = s.control ──► Actuation(asset,
//       k, u) with u[control_input] = the innermost control. A repeated step k (the plant
//       republished it) is answered with the same actuation, without stepping the loops again; an
//       earlier step is a restarted plant: the loops run on from it, and a running experiment is
//       aborted ("the plant restarted"), so a job fails at once instead of at its timeout.
//   Each level appends (r, y, u, p) to its SampleBatch, flushed every `batch` samples, whenever the
//   gain version or the experiment changes (so a batch has one version), and at shutdown; first_seq
//   numbers samples per level for loss detection. Batches go to the wire from a publisher thread
//   (a slow sample reader back-pressures that thread, never the loop; refused writes are retried). ExperimentEvent markers at experiment starts
//   and ends; GainState (reliable, transient-local) at start and after every gain command.
//   Quadcopter assets (`cascade = quad_roll`) step their levels through QuadRollHost instead: the
//   reference drives the level the flight mode names, and the levels outside it publish samples
//   with switched_off = true. ModeRequest sets the mode (taken at the next sample boundary; the
//   reply waits for it like a commit and names its effective_step); ModeState (reliable,
//   transient-local) carries the live mode, at start, on the first step and after every switch.
//   GainRequest/ExperimentCommand/ModeRequest are served by one Replier thread each (never on a listener
//   thread, which also carries the loop's samples; a full admission queue answers OVERLOADED): a
//   commit is persisted (GainStore), handed to the loop, and, while the asset is running, the reply
//   waits until the loop applied it, so GainReply.effective_step is the plant step from which the
//   new version was used. Leases (LeaseClaim, loop_host.h) keep other requesters off a loop a job
//   tunes; a mode switch is refused while any level of the asset is leased. GainState carries the
//   lease's holder and the process's incarnation (its start time), so a restart is seen at once.
//
// Wire ↔ core ids: the core loop id is "<asset>.<loop>" (core_loop_id), so hashes are unique across
// assets; a GainRequest's gains.asset_id/gains.loop_id must name the request's own loop.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "sintonia/controller/loop_host.h"
#include "sintonia/controller/quad_roll_host.h"
#include "sintonia/controller/controller_config.h"
#include "sintonia/transport/request_reply.h"

namespace sintonia::controller {

struct ControllerCounters {
  std::int64_t steps = 0;          // plant outputs answered by stepping
  std::int64_t repeats = 0;        // repeated steps answered from the last actuation
  std::int64_t ignored = 0;        // unknown assets, wrong-size outputs
  std::int64_t plant_restarts = 0; // a plant's steps began again (its experiments were aborted)
  std::int64_t gain_requests = 0;
  std::int64_t experiment_commands = 0;
  std::int64_t mode_requests = 0;
  std::int64_t overloaded = 0;      // requests answered STATUS_OVERLOADED (admission queue full)
  std::int64_t failed_writes = 0;   // batches or actuations lost (refused at shutdown, outbox full)
  std::int64_t retried_writes = 0;  // batch writes refused by a full reliable history, then retried
  std::int64_t sample_readers = 0;  // readers the sample writer has matched (recorder, tuner, ...):
                                    // batches written before a reader is matched never reach it
  std::int64_t event_readers = 0;   // the same for the experiment event writer (STARTED markers)
};

class ControllerNode {
 public:
  // Builds every loop (restoring each from `store` when given; see LoopHost) and the topics.
  // Throws std::invalid_argument or StoreError naming the loop or file. `tuners_stage`: only an
  // identity of role tuner may stage, commit, discard or lease (secured, where identities are
  // proven); others keep rollback, within allowed_requesters.
  ControllerNode(transport::Transport& transport, std::vector<AssetConfig> assets, const GainStore* store,
                 std::string service_id, bool tuners_stage);
  ~ControllerNode();
  ControllerNode(const ControllerNode&) = delete;
  ControllerNode& operator=(const ControllerNode&) = delete;

  // Publishes the descriptors and the initial GainStates, subscribes to PlantOutput and starts
  // the command workers.
  void start();
  // Stops the workers, unsubscribes and flushes the partial sample batches.
  void stop();
  ControllerCounters counters() const;

 private:
  struct Level;
  struct Asset;
  void on_output(const wire::PlantOutput& y);
  void record(Asset& a, Level& l, const LevelSignals& s, double schedule, std::int64_t step, std::int64_t stamp_ns);
  void flush(Asset& a, Level& l);
  void event(Asset& a, Level& l, const std::string& experiment_id, wire::ExperimentPhase phase, std::int64_t step,
             std::int64_t stamp_ns, const std::string& reason);
  void publish_batches();
  void publish_changed_states();
  wire::ModeReply handle_mode(const wire::ModeRequest& req);
  void publish_mode(Asset& a);
  bool switched_off(const Asset& a, const Level& l) const;
  wire::GainReply handle_gain(const wire::GainRequest& req);
  wire::ExperimentAck handle_experiment(const wire::ExperimentCommand& cmd);
  void publish_state(Asset& a, Level& l);
  Level* find(const std::string& asset_id, const std::string& loop_id, Asset** asset);
  bool wait_while_running(Asset& a, const std::function<bool()>& done);

  transport::Transport& transport_;
  std::string service_id_;
  bool tuners_stage_;
  std::vector<std::unique_ptr<Asset>> assets_;
  std::map<std::string, Asset*, std::less<>> by_asset_;

  transport::Writer<wire::Actuation> actuation_;
  transport::Writer<wire::SampleBatch> samples_;
  transport::Writer<wire::ExperimentEvent> events_;
  transport::Writer<wire::GainState> gain_state_;
  transport::Writer<wire::LoopDescriptor> loop_descriptors_;
  transport::Writer<wire::AssetDescriptor> asset_descriptors_;
  transport::Writer<wire::ModeState> mode_state_;
  std::unique_ptr<transport::Replier<wire::GainRequest, wire::GainReply>> gain_service_;
  std::unique_ptr<transport::Replier<wire::ExperimentCommand, wire::ExperimentAck>> experiment_service_;
  std::unique_ptr<transport::Replier<wire::ModeRequest, wire::ModeReply>> mode_service_;
  std::unique_ptr<transport::Subscription<wire::PlantOutput>> outputs_;
  const std::uint64_t incarnation_;

  std::atomic<bool> stop_{false};
  std::atomic<std::int64_t> failed_writes_{0}, retried_writes_{0};
  // Sample batches on their way to the publisher thread.
  std::mutex outbox_mutex_;
  std::condition_variable outbox_ready_;
  std::deque<wire::SampleBatch> outbox_;
  std::atomic<bool> outbox_closed_{false};
  std::chrono::steady_clock::time_point drain_deadline_;  // written before outbox_closed_ is set
  std::thread publisher_;
  std::atomic<std::int64_t> ignored_{0}, plant_restarts_{0}, gain_requests_count_{0}, experiment_commands_count_{0}, mode_requests_count_{0};
  std::thread state_publisher_;
};

}  // namespace sintonia::controller
