#pragma once
// The recorder daemon's node: DDS streams in, the pure Recorder in the middle, dataset requests
// answered with a file on the shared path. DDS callbacks only enqueue; one worker thread owns the
// Recorder (which is single-threaded) and does all file I/O. The queue is bounded: when the disk
// falls behind, the callbacks wait, DDS stops acknowledging, and the reliable keep-all streams push
// back on the publishers. Nothing is dropped and memory stays bounded.
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <variant>

#include "sintonia/recorder/recorder.h"
#include "sintonia/recorder/posix_file.h"
#include "sintonia/transport/request_reply.h"
#include "sintonia/transport/topics.h"

namespace sintonia::recorder {

struct NodeConfig {
  RecorderConfig recorder;
  SyncMode sync = SyncMode::kBackground;
  std::string dataset_dir;        // where dataset files are written; default <output_dir>/datasets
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
  struct DatasetJob {
    wire::DatasetRequest request;
    std::function<void(wire::DatasetReply)> done;
  };
  using Work = std::variant<wire::SampleBatch, wire::ExperimentEvent, GainCommitEvent, DatasetJob>;

  void enqueue(Work work);
  void run();
  void handle(Work& work, std::int64_t now_ns);
  wire::DatasetReply answer(const wire::DatasetRequest& request);
  void on_gain_state(const wire::GainState& state);
  void publish_heartbeat(std::int64_t now_ns);

  NodeConfig config_;
  PosixFileSystem fs_;
  Recorder recorder_;
  std::int64_t started_ns_;

  static constexpr std::size_t kQueueCapacity = 4096;  // work items (a SampleBatch each, mostly)
  static constexpr std::size_t kDatasetsWaiting = 16;    // dataset requests admitted (each reads a recording)
  std::mutex mutex_;
  std::condition_variable ready_;
  std::condition_variable room_;
  std::deque<Work> queue_;
  bool stopping_ = false;
  std::map<std::string, std::uint64_t> last_gain_version_;  // per loop, to turn state into commit events

  transport::Writer<wire::Heartbeat> heartbeat_;
  std::uint64_t heartbeat_seq_ = 0;
  std::thread worker_;  // started after everything above exists
  std::unique_ptr<transport::Subscription<wire::SampleBatch>> samples_;
  std::unique_ptr<transport::Subscription<wire::ExperimentEvent>> experiments_;
  std::unique_ptr<transport::Subscription<wire::GainState>> gains_;
  std::unique_ptr<transport::Replier<wire::DatasetRequest, wire::DatasetReply>> datasets_;
};

}  // namespace sintonia::recorder
