#pragma once
// The recorder daemon's node: DDS streams in, the pure Recorder in the middle, datasets sent back
// over DDS in chunks. DDS callbacks only enqueue; one worker thread owns the Recorder (which is
// single-threaded) and does all writing. The queue is bounded: when the disk falls behind, the
// callbacks wait, DDS stops acknowledging, and the reliable keep-all streams push back on the
// publishers. Nothing is dropped and memory stays bounded. Dataset requests run on their own few
// threads, never on the worker: they wait for the span's last sample, have the worker flush the
// loop, then read the closed data of the files that overlap the span.
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <future>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <variant>

#include "sintonia/recorder/log_rate_limiter.h"
#include "sintonia/recorder/recorder.h"
#include "sintonia/recorder/posix_file.h"
#include "sintonia/transport/request_reply.h"
#include "sintonia/transport/topics.h"

namespace sintonia::recorder {

struct NodeConfig {
  RecorderConfig recorder;
  SyncMode sync = SyncMode::kBackground;
  std::string service_id = "recorder";
  std::string vendor;
};

class RecorderNode {
 public:
  // Starts recording at once. Throws std::invalid_argument for a bad config (naming the field) and
  // transport::TransportError when a topic cannot be created.
  RecorderNode(transport::Transport& transport, NodeConfig config);
  ~RecorderNode();  // stop()
  // Closes every file cleanly (the SIGTERM path). Idempotent.
  void stop();

 private:
  // The worker flushes a loop's open chunk for a dataset request, and says when it is done, with
  // the loop's open file (never quarantined: it may be caught before its header is out).
  struct Flush {
    std::string asset_id, loop_id;
    std::shared_ptr<std::promise<std::string>> done;
  };
  using Work = std::variant<wire::SampleBatch, wire::ExperimentEvent, GainCommitEvent, Flush>;
  // What the worker has ingested of a loop: its newest sample and its experiments' end steps.
  struct Progress {
    std::int64_t last_step = -1;
    std::int64_t last_stamp_ns = 0;
    std::map<std::string, std::int64_t> end_steps;  // experiment id -> FINISHED/ABORTED step
  };

  void enqueue(Work work);
  void run();
  void handle(Work& work, std::int64_t now_ns);
  void note_progress(const Work& work);
  // Waits (at most `wait_s`) until the span's last sample is in; whether it is.
  bool wait_for_end(const wire::DatasetRequest& request, double wait_s);
  wire::DatasetReply answer(const wire::DatasetRequest& request);
  void on_gain_state(const wire::GainState& state);
  void publish_heartbeat(std::int64_t now_ns);

  NodeConfig config_;
  PosixFileSystem fs_;
  Recorder recorder_;
  std::int64_t started_ns_;

  static constexpr std::size_t kQueueCapacity = 4096;  // work items (a SampleBatch each, mostly)
  static constexpr std::size_t kDatasetsWaiting = 16;    // dataset requests admitted (each reads a recording)
  static constexpr std::size_t kDatasetWorkers = 4;      // answered at once: a dataset in memory each
  static constexpr std::size_t kEndStepsKept = 64;       // experiments remembered per loop
  static constexpr double kMaxWaitS = 60.0;              // DatasetRequest.wait_s is capped here
  std::mutex mutex_;
  std::condition_variable ready_;
  std::condition_variable room_;
  std::condition_variable ingested_;  // progress_ changed
  std::map<std::string, Progress> progress_;  // per loop "asset/loop"
  std::deque<Work> queue_;
  bool closing_ = false;   // stop() has begun: dataset requests stop waiting
  bool stopping_ = false;  // the worker ends once its queue is empty
  std::map<std::string, std::uint64_t> last_gain_version_;  // per loop, to turn state into commit events
  LogRateLimiter refusals_{5'000'000'000};  // a refusal repeated (a full disk): one line per 5 s, with the count

  transport::Writer<wire::Heartbeat> heartbeat_;
  transport::Writer<wire::DatasetChunk> chunks_;
  std::uint64_t heartbeat_seq_ = 0;
  std::thread worker_;  // started after everything above exists
  std::unique_ptr<transport::Subscription<wire::SampleBatch>> samples_;
  std::unique_ptr<transport::Subscription<wire::ExperimentEvent>> experiments_;
  std::unique_ptr<transport::Subscription<wire::GainState>> gains_;
  std::unique_ptr<transport::Replier<wire::DatasetRequest, wire::DatasetReply>> datasets_;
};

}  // namespace sintonia::recorder
