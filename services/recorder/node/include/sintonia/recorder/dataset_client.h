#pragma once
// Asking a recorder for a dataset over DDS: the request, its chunks and the reply, put together and
// checked (services/recorder/README.md, "Datasets on demand"). Safe to use from several threads at
// once; each fetch holds at most one dataset (kMaxDatasetBytes) in memory.
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <map>
#include <mutex>
#include <optional>
#include <string>

#include "sintonia/recorder/dataset_chunks.h"
#include "sintonia/transport/request_reply.h"
#include "sintonia/transport/topics.h"

namespace sintonia::recorder {

class DatasetClient {
 public:
  explicit DatasetClient(transport::Transport& transport);
  bool wait_for_service(std::chrono::milliseconds timeout) const;
  int recorders() const { return requester_.responders(); }  // discovered

  struct Fetched {
    wire::DatasetReply reply;  // any status; `file` is set only for STATUS_OK
    mcap::Bytes file;
  };
  /// Sends `request` (its request_id unique) and waits at most `timeout` for the reply and then
  /// for its chunks. nullopt with `error` set when no reply came or the chunks do not make the
  /// file the reply describes.
  std::optional<Fetched> fetch(const wire::DatasetRequest& request, std::chrono::milliseconds timeout,
                               std::string& error);
  /// Chunks of requests this client did not make (another client's), ignored.
  std::uint64_t foreign_chunks() const;

 private:
  struct Pending {
    ChunkAssembler chunks;
    std::string refused;  // why the first refused chunk was refused
  };
  void on_chunk(const wire::DatasetChunk& chunk);

  transport::Requester<wire::DatasetRequest, wire::DatasetReply> requester_;
  mutable std::mutex mutex_;
  std::condition_variable arrived_;
  std::map<std::string, Pending> pending_;  // by request id, one per fetch in progress
  std::uint64_t foreign_ = 0;
  transport::Subscription<wire::DatasetChunk> chunks_;  // last: its callback uses the above
};

}  // namespace sintonia::recorder
