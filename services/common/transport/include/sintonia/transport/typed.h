#pragma once
// Typed handles over the type-erased Transport: Writer<T>, Subscription<T> (callback) and Reader<T>
// (queue with take/wait).
#include <chrono>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "sintonia/transport/transport.h"

namespace sintonia::transport {

template <class T>
TopicSpec topic(std::string name, QosClass qos, int depth = 64) {
  return TopicSpec{std::move(name), &wire_ops<T>(), qos, depth};
}

// Polls `done` every millisecond until it holds or `timeout` passes; returns its last value.
template <class Pred>
bool wait_until(Pred done, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!done()) {
    if (std::chrono::steady_clock::now() >= deadline) return done();
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return true;
}

template <class T>
class Writer {
 public:
  Writer(Transport& transport, const TopicSpec& spec) : topic_(spec.name), raw_(transport.make_writer(spec)) {}
  // False when the backend refused the sample. Throws TransportError when a key string is longer
  // than wire::kMaxKeyStringBytes (an invariant: ids are validated where they are configured).
  bool write(const T& sample) {
    if (!wire::TypeInfo<T>::key_fits(sample)) {
      throw TransportError("topic '" + topic_ + "': key strings are limited to " +
                           std::to_string(wire::kMaxKeyStringBytes) + " bytes");
    }
    return raw_->write(&sample);
  }
  int matched_readers() const { return raw_->matched_readers(); }
  bool wait_for_readers(int count, std::chrono::milliseconds timeout) const {
    return wait_until([&] { return raw_->matched_readers() >= count; }, timeout);
  }
  bool wait_for_acks(std::chrono::milliseconds timeout) { return raw_->wait_for_acks(timeout); }

 private:
  std::string topic_;
  std::unique_ptr<RawWriter> raw_;
};

template <class T>
class Subscription {
 public:
  // `on_sample` runs on a backend thread; keep it short and copy what it needs.
  Subscription(Transport& transport, const TopicSpec& spec, std::function<void(const T&)> on_sample)
      : raw_(transport.make_reader(spec, [f = std::move(on_sample)](const void* sample, const std::string&) {
          f(*static_cast<const T*>(sample));
        })) {}
  // On an identified topic: with the identity of the sample's writer (empty if unknown).
  Subscription(Transport& transport, const TopicSpec& spec,
               std::function<void(const T&, const std::string& sender)> on_sample)
      : raw_(transport.make_reader(spec, [f = std::move(on_sample)](const void* sample, const std::string& sender) {
          f(*static_cast<const T*>(sample), sender);
        })) {}
  int matched_writers() const { return raw_->matched_writers(); }
  bool wait_for_writers(int count, std::chrono::milliseconds timeout) const {
    return wait_until([&] { return raw_->matched_writers() >= count; }, timeout);
  }

 private:
  std::unique_ptr<RawReader> raw_;
};

template <class T>
class Reader {
 public:
  Reader(Transport& transport, const TopicSpec& spec)
      : queue_(std::make_shared<Queue>()),
        sub_(transport, spec, [q = queue_](const T& sample) { q->push(sample); }) {}

  std::optional<T> take() { return queue_->pop(std::chrono::milliseconds(0)); }
  // Waits up to `timeout` for a sample.
  std::optional<T> take(std::chrono::milliseconds timeout) { return queue_->pop(timeout); }
  std::vector<T> take_all() { return queue_->drain(); }
  int matched_writers() const { return sub_.matched_writers(); }
  bool wait_for_writers(int count, std::chrono::milliseconds timeout) const {
    return sub_.wait_for_writers(count, timeout);
  }

 private:
  class Queue {
   public:
    void push(const T& sample) {
      {
        std::lock_guard lock(mutex_);
        samples_.push_back(sample);
      }
      ready_.notify_one();
    }
    std::optional<T> pop(std::chrono::milliseconds timeout) {
      std::unique_lock lock(mutex_);
      if (!ready_.wait_for(lock, timeout, [&] { return !samples_.empty(); })) return std::nullopt;
      T sample = std::move(samples_.front());
      samples_.pop_front();
      return sample;
    }
    std::vector<T> drain() {
      std::lock_guard lock(mutex_);
      std::vector<T> out(std::make_move_iterator(samples_.begin()), std::make_move_iterator(samples_.end()));
      samples_.clear();
      return out;
    }

   private:
    std::mutex mutex_;
    std::condition_variable ready_;
    std::deque<T> samples_;
  };
  std::shared_ptr<Queue> queue_;
  Subscription<T> sub_;
};

}  // namespace sintonia::transport
