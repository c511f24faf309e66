#pragma once
// Request/reply correlated by id over two topics, `<service>/request` (kCommand) and `<service>/reply`
// (kReply). Requests carry a RequestHeader `req`; replies a ReplyHeader `rep` whose request_id answers
// it. Every requester sees every reply on the topic and keeps only its own.
//
// Delivery: a requester resends a request that got no reply, with the same request id, every
// `resend_every` until its timeout (a request written just after discovery can be dropped by a reader
// that has not matched the writer yet). Services answer a request id they have answered before with
// the same reply instead of carrying it out again (ReplyCache), so a resent commit is applied once.
// Replies are transient-local, so a reply written before the service matched the requester's reader
// still arrives. Request ids must be unique per request (requester name, pid, time, counter).
#include <atomic>
#include <deque>
#include <map>
#include <unordered_map>

#include "typed.h"

namespace sintonia::transport {

template <class Req>
TopicSpec request_topic(const std::string& service) {
  return topic<Req>(service + "/request", QosClass::kCommand);
}
template <class Rep>
TopicSpec reply_topic(const std::string& service) {
  return topic<Rep>(service + "/reply", QosClass::kReply, 32);
}

// The replies to the last `capacity` request ids. Not thread-safe: its owner serialises requests.
template <class Rep>
class ReplyCache {
 public:
  explicit ReplyCache(std::size_t capacity = 256) : capacity_(capacity) {}
  const Rep* find(const std::string& request_id) const {
    auto it = replies_.find(request_id);
    return it == replies_.end() ? nullptr : &it->second;
  }
  void put(const std::string& request_id, const Rep& reply) {
    if (!replies_.emplace(request_id, reply).second) return;
    order_.push_back(request_id);
    if (order_.size() > capacity_) {
      replies_.erase(order_.front());
      order_.pop_front();
    }
  }

 private:
  std::size_t capacity_;
  std::unordered_map<std::string, Rep> replies_;
  std::deque<std::string> order_;
};

// Answers `request`: a request id seen before gets its cached reply again; a new one is handled,
// its reply stamped with the request id, cached and written.
template <class Req, class Rep, class Handle>
void answer_once(ReplyCache<Rep>& cache, Writer<Rep>& writer, const Req& request, Handle&& handle) {
  const std::string& id = request.req.request_id;
  if (const Rep* done = cache.find(id)) {
    writer.write(*done);
    return;
  }
  Rep reply = handle(request);
  reply.rep.request_id = id;
  cache.put(id, reply);
  writer.write(reply);
}

template <class Req, class Rep>
class Requester {
 public:
  Requester(Transport& transport, const std::string& service,
            std::chrono::milliseconds resend_every = std::chrono::milliseconds(1000))
      : resend_every_(resend_every),
        state_(std::make_shared<State>()),
        writer_(transport, request_topic<Req>(service)),
        replies_(transport, reply_topic<Rep>(service), [s = state_](const Rep& reply) { s->deliver(reply); }) {}

  // Sends `request` (again every resend_every) and waits for the reply with its request id. nullopt
  // on timeout.
  std::optional<Rep> call(const Req& request, std::chrono::milliseconds timeout) {
    const std::string id = request.req.request_id;
    state_->expect(id);
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    std::optional<Rep> reply;
    for (auto now = std::chrono::steady_clock::now(); !reply && now < deadline; now = std::chrono::steady_clock::now()) {
      writer_.write(request);  // a refused write is retried like a lost one
      const auto slice = std::min<std::chrono::steady_clock::duration>(resend_every_, deadline - now);
      reply = state_->wait(id, std::chrono::duration_cast<std::chrono::milliseconds>(slice));
    }
    state_->forget(id);
    return reply;
  }
  // Waits until the service's request reader and reply writer are both matched.
  bool wait_for_service(std::chrono::milliseconds timeout) const {
    return writer_.wait_for_readers(1, timeout) && replies_.wait_for_writers(1, timeout);
  }

 private:
  struct State {
    std::mutex mutex;
    std::condition_variable cv;
    std::map<std::string, std::optional<Rep>> pending;
    void expect(const std::string& id) {
      std::lock_guard lock(mutex);
      pending[id];
    }
    void forget(const std::string& id) {
      std::lock_guard lock(mutex);
      pending.erase(id);
    }
    void deliver(const Rep& reply) {
      {
        std::lock_guard lock(mutex);
        auto it = pending.find(reply.rep.request_id);
        if (it == pending.end() || it->second) return;  // another requester's, or a duplicate
        it->second = reply;
      }
      cv.notify_all();
    }
    std::optional<Rep> wait(const std::string& id, std::chrono::milliseconds timeout) {
      std::unique_lock lock(mutex);
      cv.wait_for(lock, timeout, [&] { return pending[id].has_value(); });
      return pending[id];
    }
  };
  std::chrono::milliseconds resend_every_;
  std::shared_ptr<State> state_;
  Writer<Req> writer_;
  Subscription<Rep> replies_;
};

template <class Req, class Rep>
class Replier {
 public:
  // `handle` runs on a backend thread for each new request id, one at a time; its reply's request id
  // is set for it. A resent request id gets the first reply again.
  Replier(Transport& transport, const std::string& service, std::function<Rep(const Req&)> handle)
      : shared_(std::make_shared<Shared>(transport, service, std::move(handle))),
        requests_(transport, request_topic<Req>(service), [s = shared_](const Req& request) { s->answer(request); }) {}

 private:
  struct Shared {
    Shared(Transport& transport, const std::string& service, std::function<Rep(const Req&)> h)
        : handle(std::move(h)), writer(transport, reply_topic<Rep>(service)) {}
    void answer(const Req& request) {
      std::lock_guard lock(mutex);
      answer_once(cache, writer, request, handle);
    }
    std::mutex mutex;
    std::function<Rep(const Req&)> handle;
    ReplyCache<Rep> cache;
    Writer<Rep> writer;
  };
  std::shared_ptr<Shared> shared_;
  Subscription<Req> requests_;
};

}  // namespace sintonia::transport
