#pragma once
// Request/reply correlated by id over two command topics, `<service>/request` and `<service>/reply`.
// Requests carry a RequestHeader `req`; replies a ReplyHeader `rep` whose request_id answers it. Every
// requester sees every reply on the topic and keeps only its own.
#include <atomic>
#include <map>

#include "typed.h"

namespace sintonia::transport {

template <class Req, class Rep>
class Requester {
 public:
  Requester(Transport& transport, const std::string& service)
      : state_(std::make_shared<State>()),
        writer_(transport, topic<Req>(service + "/request", QosClass::kCommand)),
        replies_(transport, topic<Rep>(service + "/reply", QosClass::kCommand),
                 [s = state_](const Rep& reply) { s->deliver(reply); }) {}

  // Sends `request` and waits for the reply with its request id. nullopt on timeout.
  std::optional<Rep> call(const Req& request, std::chrono::milliseconds timeout) {
    const std::string id = request.req.request_id;
    state_->expect(id);
    if (!writer_.write(request)) {
      state_->forget(id);
      return std::nullopt;
    }
    return state_->wait(id, timeout);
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
      auto reply = std::move(pending[id]);
      pending.erase(id);
      return reply;
    }
  };
  std::shared_ptr<State> state_;
  Writer<Req> writer_;
  Subscription<Rep> replies_;
};

template <class Req, class Rep>
class Replier {
 public:
  // `handle` runs on a backend thread for each request; its reply's request id is set for it.
  Replier(Transport& transport, const std::string& service, std::function<Rep(const Req&)> handle)
      : writer_(std::make_shared<Writer<Rep>>(transport, topic<Rep>(service + "/reply", QosClass::kCommand))),
        requests_(transport, topic<Req>(service + "/request", QosClass::kCommand),
                  [w = writer_, h = std::move(handle)](const Req& request) {
                    Rep reply = h(request);
                    reply.rep.request_id = request.req.request_id;
                    w->write(reply);
                  }) {}

 private:
  std::shared_ptr<Writer<Rep>> writer_;
  Subscription<Req> requests_;
};

}  // namespace sintonia::transport
