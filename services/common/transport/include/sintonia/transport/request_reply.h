#pragma once
// Request/reply correlated by id over two topics, `<service>/request` and `<service>/reply`.
// Requests carry a RequestHeader `req`; replies a ReplyHeader `rep` whose request_id answers it.
// Every requester sees every reply on the topic and keeps only its own.
//
// Delivery: no request is dropped silently. Request topics are reliable keep-all (a full history
// makes the requester's write fail, and it resends); a service admits requests into a bounded
// queue and answers STATUS_OVERLOADED at once, without doing anything, when the queue is full. A
// requester resends a request that got no reply, with the same request id, every `resend_every`
// until its timeout (a request written just after discovery can be dropped by a reader that has not
// matched the writer yet). Services answer a request id they have answered before with the same
// reply instead of carrying it out again (ReplyCache), and ignore a resend of one still waiting,
// so a resent commit is applied once. Replies are transient-local, so a reply written before the
// service matched the requester's reader still arrives. Request ids must be unique per request
// (requester name, pid, time, counter).
//
// Identity: request topics are identified (sender.h). The handler sees in `req.requester` the
// identity of the participant that wrote the request, proven by DDS Security when it is on,
// whatever the requester wrote there itself.
#include <atomic>
#include <deque>
#include <map>
#include <set>
#include <thread>
#include <unordered_map>

#include "sintonia/transport/typed.h"

namespace sintonia::transport {

inline constexpr int kRequestDepth = 4096;           // unacknowledged requests a topic holds
inline constexpr int kReplyDepth = 1024;             // replies kept for late-matching requesters
inline constexpr std::size_t kAdmissionCapacity = 256;  // requests waiting per service
inline constexpr std::size_t kRepliesRemembered = 4096;

template <class Req>
TopicSpec request_topic(const std::string& service) {
  TopicSpec spec = topic<Req>(service + "/request", QosClass::kStreamReliable, kRequestDepth);
  spec.identified = true;
  return spec;
}
template <class Rep>
TopicSpec reply_topic(const std::string& service) {
  return topic<Rep>(service + "/reply", QosClass::kReply, kReplyDepth);
}

// The replies to the last `capacity` request ids. Not thread-safe: its owner serialises requests.
template <class Rep>
class ReplyCache {
 public:
  explicit ReplyCache(std::size_t capacity = kRepliesRemembered) : capacity_(capacity) {}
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

template <class Req, class Rep>
class Requester {
 public:
  Requester(Transport& transport, const std::string& service,
            std::chrono::milliseconds resend_every = std::chrono::milliseconds(1000))
      : resend_every_(resend_every),
        state_(std::make_shared<State>()),
        writer_(transport, request_topic<Req>(service)),
        replies_(transport, reply_topic<Rep>(service), [s = state_](const Rep& reply) { s->deliver(reply); }) {}

  // Sends `request` (again every resend_every) and waits for the reply with its request id. A
  // STATUS_OVERLOADED reply (nothing was done) is resent after resend_every, and returned only
  // if the timeout passes without another reply. Every responder of the service reads the request
  // (one controller per vehicle, say), and those that do not hold what it names answer
  // STATUS_NOT_FOUND: that answer is returned only once every discovered responder has given it
  // (or at the timeout), so the one that does hold it is heard. nullopt on timeout without any reply.
  std::optional<Rep> call(const Req& request, std::chrono::milliseconds timeout) {
    const std::string id = request.req.request_id;
    state_->expect(id);
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    std::optional<Rep> overloaded;
    for (auto now = std::chrono::steady_clock::now(); now < deadline; now = std::chrono::steady_clock::now()) {
      writer_.write(request);  // a refused write is retried like a lost one
      const auto slice = std::min<std::chrono::steady_clock::duration>(resend_every_, deadline - now);
      const auto all = static_cast<std::size_t>(std::max(1, responders()));
      std::optional<Rep> reply = state_->wait(id, std::chrono::duration_cast<std::chrono::milliseconds>(slice), all);
      if (!reply) continue;
      if (reply->rep.status != wire::ReplyStatus::STATUS_OVERLOADED) {
        state_->forget(id);
        return reply;
      }
      overloaded = std::move(reply);
      state_->expect(id);  // wait for the resend's reply
      std::this_thread::sleep_until(std::min(deadline, now + resend_every_));
    }
    std::optional<Rep> not_found = state_->not_found(id);
    state_->forget(id);
    return not_found ? not_found : overloaded;
  }
  // How many responders' request readers are matched (discovered services).
  int responders() const { return writer_.matched_readers(); }
  // Waits until the service's request reader and reply writer are both matched.
  bool wait_for_service(std::chrono::milliseconds timeout) const {
    return writer_.wait_for_readers(1, timeout) && replies_.wait_for_writers(1, timeout);
  }

 private:
  struct State {
    struct Slot {
      std::optional<Rep> reply;
      std::optional<Rep> not_found;       // the latest STATUS_NOT_FOUND,
      std::set<std::string> not_found_by;  // from these responders
    };
    std::mutex mutex;
    std::condition_variable cv;
    std::map<std::string, Slot> pending;
    void expect(const std::string& id) {
      std::lock_guard lock(mutex);
      pending[id].reply.reset();
    }
    void forget(const std::string& id) {
      std::lock_guard lock(mutex);
      pending.erase(id);
    }
    std::optional<Rep> not_found(const std::string& id) {
      std::lock_guard lock(mutex);
      const auto it = pending.find(id);
      return it == pending.end() ? std::nullopt : it->second.not_found;
    }
    void deliver(const Rep& reply) {
      {
        std::lock_guard lock(mutex);
        auto it = pending.find(reply.rep.request_id);
        if (it == pending.end() || it->second.reply) return;  // another requester's, or a duplicate
        if (reply.rep.status == wire::ReplyStatus::STATUS_NOT_FOUND) {
          it->second.not_found = reply;
          it->second.not_found_by.insert(reply.rep.responder);
        } else {
          it->second.reply = reply;
        }
      }
      cv.notify_all();
    }
    // The reply, or the NOT_FOUND once `responders` responders have said so.
    std::optional<Rep> wait(const std::string& id, std::chrono::milliseconds timeout, std::size_t responders) {
      std::unique_lock lock(mutex);
      Slot& slot = pending[id];
      const auto all_said_not_found = [&] { return slot.not_found && slot.not_found_by.size() >= responders; };
      cv.wait_for(lock, timeout, [&] { return slot.reply.has_value() || all_said_not_found(); });
      if (slot.reply) return slot.reply;
      if (all_said_not_found()) return slot.not_found;
      return std::nullopt;
    }
  };
  std::chrono::milliseconds resend_every_;
  std::shared_ptr<State> state_;
  Writer<Req> writer_;
  Subscription<Rep> replies_;
};

// Serves one request/reply service. The backend thread only admits requests; `handle` runs on the
// replier's own thread, one request at a time, in arrival order, and its reply is stamped with the
// request id, remembered and written. A request id answered before gets its reply again; one still
// waiting is not queued twice; when `capacity` requests wait, another is answered STATUS_OVERLOADED
// at once (not remembered: its resend is served once there is room). An exception from `handle`
// becomes a STATUS_ERROR reply with its message.
template <class Req, class Rep>
class Replier {
 public:
  // `workers` threads answer (each request once; with more than one, in no particular order).
  Replier(Transport& transport, const std::string& service, std::string responder,
          std::function<Rep(const Req&)> handle, std::size_t capacity = kAdmissionCapacity, std::size_t workers = 1)
      : shared_(std::make_shared<Shared>(transport, service, std::move(responder), std::move(handle), capacity)),
        requests_(std::make_unique<Subscription<Req>>(
            transport, request_topic<Req>(service),
            [s = shared_](const Req& request, const std::string& sender) { s->admit(request, sender); })) {
    for (std::size_t i = 0; i < workers; ++i) shared_->threads.emplace_back([s = shared_] { s->run(); });
  }
  ~Replier() {
    requests_.reset();  // no more admissions
    {
      std::lock_guard lock(shared_->mutex);
      shared_->stopping = true;
    }
    shared_->ready.notify_all();
    for (auto& t : shared_->threads) t.join();  // after the requests in progress; those still waiting are not answered
  }
  Replier(const Replier&) = delete;
  Replier& operator=(const Replier&) = delete;
  // Requests answered STATUS_OVERLOADED so far.
  std::uint64_t overloaded() const { return shared_->overloaded.load(); }

 private:
  struct Shared {
    Shared(Transport& transport, const std::string& service, std::string who, std::function<Rep(const Req&)> h,
           std::size_t cap)
        : responder(std::move(who)), handle(std::move(h)), capacity(cap), writer(transport, reply_topic<Rep>(service)) {}
    void admit(const Req& received, const std::string& sender) {
      if (sender.empty()) {  // a writer outside every sender partition: nobody vouches for it
        refuse(received.req.request_id, wire::ReplyStatus::STATUS_UNAUTHORIZED,
               responder + ": the sender's identity is unknown; nothing was done");
        return;
      }
      Req request = received;
      request.req.requester = sender;  // the identity the transport proved, never the message's word
      const std::string& id = request.req.request_id;
      std::unique_lock lock(mutex);
      if (const Rep* done = cache.find(id)) {
        const Rep again = *done;
        lock.unlock();
        writer.write(again);
        return;
      }
      if (waiting_ids.count(id)) return;  // answered when its turn comes
      if (waiting.size() >= capacity) {
        lock.unlock();
        overloaded.fetch_add(1);
        refuse(id, wire::ReplyStatus::STATUS_OVERLOADED,
               responder + ": " + std::to_string(capacity) + " requests are waiting; nothing was done, resend later");
        return;
      }
      waiting_ids.insert(id);
      waiting.push_back(std::move(request));
      lock.unlock();
      ready.notify_one();
    }
    // Answers at once, without remembering the answer: nothing was done.
    void refuse(const std::string& id, wire::ReplyStatus status, const std::string& reason) {
      Rep refused;
      refused.rep.request_id = id;
      refused.rep.responder = responder;
      refused.rep.status = status;
      refused.rep.reason = reason;
      writer.write(refused);
    }
    void run() {
      for (;;) {
        std::unique_lock lock(mutex);
        ready.wait(lock, [&] { return stopping || !waiting.empty(); });
        if (stopping) return;
        const Req request = std::move(waiting.front());
        waiting.pop_front();
        lock.unlock();
        Rep reply;
        try {
          reply = handle(request);
        } catch (const std::exception& e) {
          reply = Rep{};
          reply.rep.responder = responder;
          reply.rep.status = wire::ReplyStatus::STATUS_ERROR;
          reply.rep.reason = e.what();
        }
        reply.rep.request_id = request.req.request_id;
        if (reply.rep.responder.empty()) reply.rep.responder = responder;
        lock.lock();
        cache.put(reply.rep.request_id, reply);
        waiting_ids.erase(reply.rep.request_id);
        lock.unlock();
        writer.write(reply);
      }
    }
    const std::string responder;
    const std::function<Rep(const Req&)> handle;
    const std::size_t capacity;
    std::mutex mutex;
    std::condition_variable ready;
    std::deque<Req> waiting;
    std::set<std::string> waiting_ids;
    ReplyCache<Rep> cache;
    bool stopping = false;
    std::atomic<std::uint64_t> overloaded{0};
    Writer<Rep> writer;
    std::vector<std::thread> threads;
  };
  std::shared_ptr<Shared> shared_;
  std::unique_ptr<Subscription<Req>> requests_;
};

}  // namespace sintonia::transport
