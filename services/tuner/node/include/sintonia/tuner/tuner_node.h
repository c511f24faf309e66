#pragma once
// The tuner daemon's node: the job engine (services/tuner/job, a functional core) behind DDS.
//
//   TuningRequest / JobControl ──► [Replier thread: bounded admission, OVERLOADED when full] hand
//                                   to the worker, wait for the engine's verdict, reply with it
//   ExperimentEvent, GainState, SampleBatch (experiment samples only) ──► worker queue
//   worker thread: owns the JobEngine; JobEngine::on_time every 100 ms; carries out the actions:
//       StartExperiment / StopExperiment ──► experiments outbox ──► ExperimentCommand (controller)
//       RequestDataset                   ──► datasets outbox ──► DatasetClient (recorder): the
//                                            recorder waits for the experiment's last sample,
//                                            sends the MCAP file in chunks, decoded with
//                                            load_loops(); no dataset: on_dataset_error with the reason
//       GainRequest                      ──► gains outbox ──► GainRequest (controller), with the
//                                            job's id and lease; the reply (or its absence) back as
//                                            a GainReplyEvent
//       PublishStatus / PublishResult    ──► JobStatus / JobResult (transient-local)
//       WriteJournal                     ──► journal file (fsync) when a state dir is given
//       WriteReport                      ──► <report_dir>/<job_id>/ report.json, report.md, trial CSVs and PNGs (report_writer.h)
//   Each outbox is a few threads doing blocking calls and feeding the reply back to the worker as
//   an event, so neither the worker nor a DDS callback ever blocks on a reply (a DDS thread blocked
//   on a reply that the same thread must deliver would deadlock). Calls for one asset stay in
//   order on one thread (a cascade's levels as before); different assets' calls run in parallel
//   (many jobs at once).
//
// Restart: the journal's records are replayed (replay_journal) before any request is served: the
// interrupted jobs' experiments are stopped, staged sets discarded, commits rolled back, and a
// final record and a PHASE_FAILED JobResult are written for each.
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "sintonia/recorder/dataset_client.h"
#include "sintonia/transport/request_reply.h"
#include "sintonia/tuner/job_engine.h"
#include "sintonia/tuner/journal_file.h"
#include "sintonia/transport/topics.h"

namespace sintonia::tuner {

struct TunerNodeConfig {
  std::vector<LoopConfig> loops;  // from the fleet file (same sections as the controller's)
  std::string state_dir;          // journal at <state_dir>/journal.bin; empty: no journal
  std::string report_dir = "reports";
  std::string service_id = "tuner";
  std::string vendor;
  double dataset_wait_s = 10.0;   // how long the recorder may wait for an experiment's last sample
  int dataset_attempts = 4;       // a dataset with no reply, refused or whose chunks did not all
                                  // come is asked for again, 0.5 s apart
  double call_timeout_s = 15.0;   // per service call (a commit waits for the loop to apply it)
};

struct TunerCounters {
  std::uint64_t requests = 0, accepted = 0, controls = 0, actions = 0, calls_failed = 0, jobs_recovered = 0;
  std::size_t active_jobs = 0;
  std::size_t gain_states_seen = 0;  // loops of the table whose GainState arrived
  int controllers = 0, recorders = 0;  // discovered experiment and dataset services
};

class TunerNode {
 public:
  /// Opens the journal (state_dir), replays it, creates the topics and starts the threads.
  /// Throws std::invalid_argument naming the field (loops, state_dir) and std::runtime_error for a
  /// journal I/O error; transport::TransportError when a topic cannot be created.
  TunerNode(transport::Transport& transport, TunerNodeConfig config);
  ~TunerNode();  // stop()
  TunerNode(const TunerNode&) = delete;
  TunerNode& operator=(const TunerNode&) = delete;
  /// Stops the inputs, then the outboxes and the worker. Idempotent.
  void stop();
  TunerCounters counters() const;
  // "<asset>/<loop>" of the configured loops whose GainState has not arrived.
  std::vector<std::string> loops_without_gain_state() const;

 private:
  using Work = std::function<void()>;
  class Outbox;
  static constexpr std::size_t kCallThreads = 8;     // per outbox of controller calls (experiments, gains)
  static constexpr std::size_t kDatasetThreads = 4;  // the recorder answers four datasets at once

  void enqueue(Work work);
  void run();
  double now_s() const;
  void carry_out(std::vector<Action> actions);
  void start_experiment(const StartExperiment& s);
  void stop_experiment(const StopExperiment& s);
  void request_dataset(const RequestDataset& d);
  void gain_command(wire::GainRequest req);
  void publish_heartbeat();
  // Runs `decide` (returning {reply, actions}) on the worker; answers with its reply, then carries
  // out the actions. An exception becomes a STATUS_ERROR reply; no answer within 10 s, too.
  template <class Reply, class Decide>
  Reply ask_worker(const std::string& job_id, Decide decide);
  wire::TuningReply on_request(const wire::TuningRequest& r);
  wire::JobControlReply on_control(const wire::JobControl& c);
  std::string next_request_id();
  void recover();

  TunerNodeConfig config_;
  std::chrono::steady_clock::time_point started_;
  std::int64_t started_ns_;
  JobEngine engine_;  // worker thread only
  std::unique_ptr<JournalWriter> journal_;
  std::vector<Action> recovery_;

  mutable std::mutex mutex_;
  std::condition_variable ready_;
  std::deque<Work> queue_;
  bool stopping_ = false;
  TunerCounters counters_;
  std::map<std::string, std::uint64_t> active_version_;  // "<asset>/<loop>" -> GainState version
  std::atomic<std::uint64_t> request_seq_{0};
  // Experiments by id: the loop they excite and their marker stamps (for datasets of another
  // level of the cascade, which carries no markers of its own: asked for by time range).
  struct ExperimentSpan {
    std::string loop_id;
    std::int64_t start_ns = 0, end_ns = 0;
  };
  std::map<std::string, ExperimentSpan> experiments_seen_;

  transport::Writer<wire::JobStatus> status_;
  transport::Writer<wire::JobResult> results_;
  transport::Writer<wire::Heartbeat> heartbeat_;
  std::uint64_t heartbeat_seq_ = 0;
  transport::Requester<wire::ExperimentCommand, wire::ExperimentAck> experiments_;
  transport::Requester<wire::GainRequest, wire::GainReply> gains_;
  recorder::DatasetClient datasets_;
  std::unique_ptr<Outbox> experiment_box_, gain_box_, dataset_box_;
  std::thread worker_;
  std::unique_ptr<transport::Subscription<wire::ExperimentEvent>> events_;
  std::unique_ptr<transport::Subscription<wire::GainState>> gain_state_;
  std::unique_ptr<transport::Subscription<wire::SampleBatch>> samples_;
  std::unique_ptr<transport::Replier<wire::TuningRequest, wire::TuningReply>> tuning_;
  std::unique_ptr<transport::Replier<wire::JobControl, wire::JobControlReply>> control_;
};

/// The engine's loop table from a fleet file's [asset]/[loop] sections (the controller's own
/// parser, so both daemons agree): descriptor, spec and version 1 of the initial gains (the live
/// GainState replaces it). Throws fleet::ConfigError naming the file, line and key.
std::vector<LoopConfig> loops_from_fleet_file(const std::string& path);

}  // namespace sintonia::tuner
