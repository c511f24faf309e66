#include "sintonia/transport/inproc_transport.h"

#include <map>
#include <mutex>
#include <vector>

#include "sintonia/transport/topic_registry.h"

namespace sintonia::transport {
namespace {

struct Sample {
  const WireOps* ops;
  void* data;
  Sample(const WireOps* o, const void* from) : ops(o), data(o->create()) { o->copy(from, data); }
  Sample(const Sample&) = delete;
  Sample& operator=(const Sample&) = delete;
  ~Sample() { ops->destroy(data); }
};

// A reader's slot; the recursive mutex lets a callback publish to its own topic.
struct Endpoint {
  std::recursive_mutex mutex;
  bool alive = true;
  RawCallback callback;
};

struct Topic {
  std::vector<std::weak_ptr<Endpoint>> readers;
  int writers = 0;
  std::map<std::string, std::shared_ptr<Sample>> state;  // kState: last sample per key
};

class Bus {
 public:
  std::mutex mutex;
  TopicRegistry registry;
  std::map<std::string, Topic> topics;
};

std::shared_ptr<Bus> bus_for(int domain, const std::string& partition) {
  static std::mutex mutex;
  static std::map<std::pair<int, std::string>, std::weak_ptr<Bus>> buses;
  std::lock_guard lock(mutex);
  auto& weak = buses[{domain, partition}];
  auto bus = weak.lock();
  if (!bus) {
    bus = std::make_shared<Bus>();
    weak = bus;
  }
  return bus;
}

void deliver(const std::shared_ptr<Endpoint>& endpoint, const void* sample, const std::string& sender) {
  std::lock_guard lock(endpoint->mutex);
  if (endpoint->alive) endpoint->callback(sample, sender);
}

class InprocWriter : public RawWriter {
 public:
  InprocWriter(std::shared_ptr<Bus> bus, TopicSpec spec, std::string sender)
      : bus_(std::move(bus)), spec_(std::move(spec)), sender_(spec_.identified ? std::move(sender) : std::string()) {
    std::lock_guard lock(bus_->mutex);
    ++bus_->topics[spec_.name].writers;
  }
  ~InprocWriter() override {
    std::lock_guard lock(bus_->mutex);
    --bus_->topics[spec_.name].writers;
  }
  bool write(const void* sample) override {
    std::vector<std::shared_ptr<Endpoint>> readers;
    {
      std::lock_guard lock(bus_->mutex);
      Topic& t = bus_->topics[spec_.name];
      if (spec_.qos == QosClass::kState) {
        t.state[spec_.ops->key(sample)] = std::make_shared<Sample>(spec_.ops, sample);
      }
      for (auto& weak : t.readers) {
        if (auto r = weak.lock()) readers.push_back(std::move(r));
      }
    }
    for (auto& r : readers) deliver(r, sample, sender_);
    return true;
  }
  bool wait_for_acks(std::chrono::milliseconds) override { return true; }  // delivery is synchronous
  int matched_readers() const override {
    std::lock_guard lock(bus_->mutex);
    int n = 0;
    for (auto& weak : bus_->topics[spec_.name].readers) n += weak.expired() ? 0 : 1;
    return n;
  }

 private:
  std::shared_ptr<Bus> bus_;
  TopicSpec spec_;
  const std::string sender_;  // this transport's identity on identified topics
};

class InprocReader : public RawReader {
 public:
  InprocReader(std::shared_ptr<Bus> bus, TopicSpec spec, RawCallback callback)
      : bus_(std::move(bus)), spec_(std::move(spec)), endpoint_(std::make_shared<Endpoint>()) {
    endpoint_->callback = std::move(callback);
    std::vector<std::shared_ptr<Sample>> history;
    {
      std::lock_guard lock(bus_->mutex);
      Topic& t = bus_->topics[spec_.name];
      t.readers.push_back(endpoint_);
      for (auto& [key, sample] : t.state) history.push_back(sample);
    }
    for (auto& s : history) deliver(endpoint_, s->data, std::string());  // state topics are not identified
  }
  ~InprocReader() override {
    std::lock_guard lock(endpoint_->mutex);  // waits for a callback in flight
    endpoint_->alive = false;
  }
  int matched_writers() const override {
    std::lock_guard lock(bus_->mutex);
    return bus_->topics[spec_.name].writers;
  }

 private:
  std::shared_ptr<Bus> bus_;
  TopicSpec spec_;
  std::shared_ptr<Endpoint> endpoint_;
};

class InprocTransport : public Transport {
 public:
  explicit InprocTransport(const Config& config)
      : bus_(bus_for(config.domain_id, config.partition)), identity_(config.identity) {}
  std::unique_ptr<RawWriter> make_writer(const TopicSpec& spec) override {
    bus_->registry.check(spec);
    return std::make_unique<InprocWriter>(bus_, spec, identity_);
  }
  std::unique_ptr<RawReader> make_reader(const TopicSpec& spec, RawCallback on_sample) override {
    bus_->registry.check(spec);
    return std::make_unique<InprocReader>(bus_, spec, std::move(on_sample));
  }
  Backend backend() const override { return Backend::kInproc; }

 private:
  std::shared_ptr<Bus> bus_;
  const std::string identity_;
};

}  // namespace

std::unique_ptr<Transport> make_inproc_transport(const Config& config) {
  return std::make_unique<InprocTransport>(config);
}

}  // namespace sintonia::transport
