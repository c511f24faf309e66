#include "sintonia/recorder/dataset_client.h"

namespace sintonia::recorder {

DatasetClient::DatasetClient(transport::Transport& transport)
    : requester_(transport, transport::topics::kServiceDatasets),
      chunks_(transport, transport::topics::dataset_chunks(), [this](const wire::DatasetChunk& c) { on_chunk(c); }) {}

bool DatasetClient::wait_for_service(std::chrono::milliseconds timeout) const {
  return requester_.wait_for_service(timeout) && chunks_.wait_for_writers(1, timeout);
}

std::uint64_t DatasetClient::foreign_chunks() const {
  std::lock_guard lock(mutex_);
  return foreign_;
}

void DatasetClient::on_chunk(const wire::DatasetChunk& c) {
  {
    std::lock_guard lock(mutex_);
    const auto it = pending_.find(c.request_id);
    if (it == pending_.end()) {
      ++foreign_;
      return;
    }
    std::string why = it->second.chunks.add(c);
    if (!why.empty() && it->second.refused.empty()) it->second.refused = std::move(why);
  }
  arrived_.notify_all();
}

std::optional<DatasetClient::Fetched> DatasetClient::fetch(const wire::DatasetRequest& request,
                                                           std::chrono::milliseconds timeout, std::string& error) {
  const std::string& id = request.req.request_id;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  {
    std::lock_guard lock(mutex_);
    pending_[id] = Pending{};
  }
  const auto forget = [&] {
    std::lock_guard lock(mutex_);
    pending_.erase(id);
  };
  auto reply = requester_.call(request, timeout);
  if (!reply) {
    forget();
    error = "no DatasetReply from the recorder within " + std::to_string(timeout.count()) + " ms";
    return std::nullopt;
  }
  Fetched out{*reply, {}};
  if (reply->rep.status != wire::ReplyStatus::STATUS_OK) {
    forget();
    return out;
  }
  // The chunks were written before the reply, on another stream: they are here or on their way.
  std::unique_lock lock(mutex_);
  Pending& p = pending_[id];
  arrived_.wait_until(lock, std::max(deadline, std::chrono::steady_clock::now() + std::chrono::seconds(2)),
                      [&] { return p.chunks.complete(); });
  error = p.chunks.assemble(*reply, out.file);
  if (!error.empty() && !p.refused.empty()) error += " (" + p.refused + ")";
  pending_.erase(id);
  if (!error.empty()) {
    error = "dataset " + id + ": " + error;
    return std::nullopt;
  }
  return out;
}

}  // namespace sintonia::recorder
