#include "fast_transport.h"

#include <array>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <map>
#include <mutex>

#include "sintonia/transport/topic_registry.h"
#include "fast_convert.h"
#include "sintoniaPubSubTypes.h"

namespace sintonia::transport {
namespace {

namespace dds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

constexpr const char* kProfileName = "sintonia";
constexpr int kMaxInstances = 1024;

struct FastTypeSupport {
  dds::TopicDataType* (*make_type)();
  void (*to_vendor)(const void* wire_sample, void* vendor_sample);
  void (*from_vendor)(const void* vendor_sample, void* wire_sample);
};

const FastTypeSupport& type_support(wire::TypeId id) {
  static const auto table = [] {
    std::array<FastTypeSupport, wire::kTypeCount> t{};
#define SINTONIA_FAST_SUPPORT(W, V)                                                          \
  t[static_cast<int>(wire::TypeId::W)] = FastTypeSupport{                                   \
      []() -> dds::TopicDataType* { return new V##PubSubType(); },                          \
      [](const void* w, void* v) {                                                          \
        fast_convert::convert(*static_cast<const wire::W*>(w), *static_cast<V*>(v));       \
      },                                                                                    \
      [](const void* v, void* w) {                                                          \
        fast_convert::convert(*static_cast<const V*>(v), *static_cast<wire::W*>(w));       \
      }};
    SINTONIA_FOR_EACH_WIRE_TYPE(SINTONIA_FAST_SUPPORT)
#undef SINTONIA_FAST_SUPPORT
    return t;
  }();
  return table[static_cast<int>(id)];
}

template <class Qos>
void apply_qos(const TopicSpec& spec, Qos& q) {
  const bool state = spec.qos == QosClass::kState;
  const int depth = state ? 1 : spec.depth;
  q.reliability().kind = spec.qos == QosClass::kStreamBestEffort ? dds::BEST_EFFORT_RELIABILITY_QOS
                                                                 : dds::RELIABLE_RELIABILITY_QOS;
  q.reliability().max_blocking_time = eprosima::fastrtps::Duration_t(0, 200'000'000);
  const bool durable = state || spec.qos == QosClass::kReply;
  q.durability().kind = durable ? dds::TRANSIENT_LOCAL_DURABILITY_QOS : dds::VOLATILE_DURABILITY_QOS;
  q.history().kind = spec.qos == QosClass::kStreamReliable ? dds::KEEP_ALL_HISTORY_QOS : dds::KEEP_LAST_HISTORY_QOS;
  q.history().depth = depth;
  q.resource_limits().max_instances = kMaxInstances;
  q.resource_limits().max_samples_per_instance = depth;
  q.resource_limits().max_samples = kMaxInstances * depth;
  // Data sharing would bypass the loopback-only UDP transport between Fast DDS processes.
  q.data_sharing().off();
}

class FastParticipant {
 public:
  explicit FastParticipant(const Config& config) {
    auto* factory = dds::DomainParticipantFactory::get_instance();
    if (factory->load_XML_profiles_file(config.vendor_config) != ReturnCode_t::RETCODE_OK) {
      throw TransportError("Fast DDS: cannot load XML profile file '" + config.vendor_config +
                           "' (missing, unreadable or malformed XML)");
    }
    dds::DomainParticipantQos qos;
    if (factory->get_participant_qos_from_profile(kProfileName, qos) != ReturnCode_t::RETCODE_OK) {
      throw TransportError("Fast DDS: XML profile file '" + config.vendor_config +
                           "' has no participant profile named '" + kProfileName + "'");
    }
    qos.name(config.participant_name);
    participant_ = factory->create_participant(static_cast<dds::DomainId_t>(config.domain_id), qos);
    if (participant_ == nullptr) {
      throw TransportError("Fast DDS: cannot create a participant on domain " +
                           std::to_string(config.domain_id) + " with profile '" + config.vendor_config + "'");
    }
    dds::PublisherQos pub_qos = dds::PUBLISHER_QOS_DEFAULT;
    pub_qos.partition().push_back(config.partition.c_str());
    dds::SubscriberQos sub_qos = dds::SUBSCRIBER_QOS_DEFAULT;
    sub_qos.partition().push_back(config.partition.c_str());
    publisher_ = participant_->create_publisher(pub_qos);
    subscriber_ = participant_->create_subscriber(sub_qos);
    if (publisher_ == nullptr || subscriber_ == nullptr) {
      participant_->delete_contained_entities();
      factory->delete_participant(participant_);
      throw TransportError("Fast DDS: cannot create publisher/subscriber for partition '" +
                           config.partition + "'");
    }
  }
  ~FastParticipant() {
    participant_->delete_contained_entities();
    dds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  }

  // Checks the topic against earlier uses and registers its type once; returns the type.
  dds::TypeSupport type_for(const TopicSpec& spec) {
    registry_.check(spec);
    std::lock_guard lock(mutex_);
    const std::string type_name(spec.ops->type_name);
    dds::TypeSupport type = participant_->find_type(type_name);
    if (!type.empty()) return type;
    type = dds::TypeSupport(type_support(spec.ops->id).make_type());
    if (type.register_type(participant_) != ReturnCode_t::RETCODE_OK) {
      throw TransportError("Fast DDS: cannot register type " + type_name);
    }
    return type;
  }

  dds::Topic* topic(const TopicSpec& spec) {
    type_for(spec);
    std::lock_guard lock(mutex_);
    auto it = topics_.find(spec.name);
    if (it != topics_.end()) return it->second;
    dds::Topic* t = participant_->create_topic(spec.name, std::string(spec.ops->type_name), dds::TOPIC_QOS_DEFAULT);
    if (t == nullptr) throw TransportError("Fast DDS: cannot create topic '" + spec.name + "'");
    topics_[spec.name] = t;
    return t;
  }
  dds::Publisher* publisher() { return publisher_; }
  dds::Subscriber* subscriber() { return subscriber_; }

 private:
  dds::DomainParticipant* participant_ = nullptr;
  dds::Publisher* publisher_ = nullptr;
  dds::Subscriber* subscriber_ = nullptr;
  TopicRegistry registry_;
  std::mutex mutex_;
  std::map<std::string, dds::Topic*> topics_;
};

// A vendor sample created by the type, destroyed by it.
class VendorSample {
 public:
  explicit VendorSample(dds::TypeSupport type) : type_(std::move(type)), data_(type_->createData()) {}
  ~VendorSample() { type_->deleteData(data_); }
  VendorSample(const VendorSample&) = delete;
  VendorSample& operator=(const VendorSample&) = delete;
  void* get() { return data_; }

 private:
  dds::TypeSupport type_;
  void* data_;
};

class FastWriter : public RawWriter {
 public:
  FastWriter(std::shared_ptr<FastParticipant> p, const TopicSpec& spec)
      : p_(std::move(p)), support_(type_support(spec.ops->id)),
        sample_(p_->type_for(spec)) {
    dds::Topic* t = p_->topic(spec);
    dds::DataWriterQos q = dds::DATAWRITER_QOS_DEFAULT;
    apply_qos(spec, q);
    // Cyclone readers acknowledge only on heartbeats: the 3 s default stalls reliable traffic.
    q.reliable_writer_qos().times.heartbeatPeriod = eprosima::fastrtps::Duration_t(0, 100'000'000);
    writer_ = p_->publisher()->create_datawriter(t, q);
    if (writer_ == nullptr) throw TransportError("Fast DDS: cannot create a writer on '" + spec.name + "'");
  }
  ~FastWriter() override { p_->publisher()->delete_datawriter(writer_); }
  bool write(const void* sample) override {
    std::lock_guard lock(mutex_);
    support_.to_vendor(sample, sample_.get());
    return writer_->write(sample_.get());
  }
  bool wait_for_acks(std::chrono::milliseconds timeout) override {
    const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(timeout).count();
    const eprosima::fastrtps::Duration_t max_wait(static_cast<std::int32_t>(ns / 1'000'000'000),
                                                  static_cast<std::uint32_t>(ns % 1'000'000'000));
    return writer_->wait_for_acknowledgments(max_wait) == ReturnCode_t::RETCODE_OK;
  }
  int matched_readers() const override {
    dds::PublicationMatchedStatus status;
    writer_->get_publication_matched_status(status);
    return status.current_count;
  }

 private:
  std::shared_ptr<FastParticipant> p_;
  const FastTypeSupport& support_;
  std::mutex mutex_;  // guards sample_, the conversion buffer
  VendorSample sample_;
  dds::DataWriter* writer_ = nullptr;
};

class FastReader : public RawReader, private dds::DataReaderListener {
 public:
  FastReader(std::shared_ptr<FastParticipant> p, const TopicSpec& spec, RawCallback callback)
      : p_(std::move(p)), ops_(*spec.ops), support_(type_support(spec.ops->id)),
        sample_(p_->type_for(spec)),
        wire_sample_(ops_.create()), callback_(std::move(callback)) {
    dds::Topic* t = p_->topic(spec);
    dds::DataReaderQos q = dds::DATAREADER_QOS_DEFAULT;
    apply_qos(spec, q);
    reader_ = p_->subscriber()->create_datareader(t, q, this);
    if (reader_ == nullptr) throw TransportError("Fast DDS: cannot create a reader on '" + spec.name + "'");
  }
  ~FastReader() override {
    reader_->set_listener(nullptr);
    p_->subscriber()->delete_datareader(reader_);
    ops_.destroy(wire_sample_);
  }
  int matched_writers() const override {
    dds::SubscriptionMatchedStatus status;
    reader_->get_subscription_matched_status(status);
    return status.current_count;
  }

 private:
  void on_data_available(dds::DataReader* reader) override {
    std::lock_guard lock(mutex_);
    dds::SampleInfo info;
    while (reader->take_next_sample(sample_.get(), &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      support_.from_vendor(sample_.get(), wire_sample_);
      callback_(wire_sample_);
    }
  }

  std::shared_ptr<FastParticipant> p_;
  const WireOps& ops_;
  const FastTypeSupport& support_;
  std::mutex mutex_;
  VendorSample sample_;
  void* wire_sample_;
  RawCallback callback_;
  dds::DataReader* reader_ = nullptr;
};

class FastTransport : public Transport {
 public:
  explicit FastTransport(const Config& config) : p_(std::make_shared<FastParticipant>(config)) {}
  std::unique_ptr<RawWriter> make_writer(const TopicSpec& spec) override {
    return std::make_unique<FastWriter>(p_, spec);
  }
  std::unique_ptr<RawReader> make_reader(const TopicSpec& spec, RawCallback on_sample) override {
    return std::make_unique<FastReader>(p_, spec, std::move(on_sample));
  }
  Backend backend() const override { return Backend::kFast; }

 private:
  std::shared_ptr<FastParticipant> p_;
};

}  // namespace

std::unique_ptr<Transport> make_fast_transport(const Config& config) {
  return std::make_unique<FastTransport>(config);
}

}  // namespace sintonia::transport
