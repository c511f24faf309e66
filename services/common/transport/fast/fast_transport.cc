#include "fast_transport.h"

#include <array>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/log/Log.hpp>
#include <fastdds/dds/log/StdoutErrConsumer.hpp>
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
#include <algorithm>
#include <map>
#include <optional>
#include <mutex>

#include "sintonia/transport/security.h"
#include "sintonia/transport/sender.h"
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

// The standard plugins, given the checked files (security.h).
// (Fast DDS wants file:// URIs: "file:/x" is "Unsupported URI format".)
void add_security(const Config& config, dds::DomainParticipantQos& qos) {
  const SecurityFiles f = check_security(config.security_dir, config.identity);
  auto& props = qos.properties().properties();
  const auto set = [&props](const std::string& name, const std::string& value) { props.emplace_back(name, value); };
  const std::string auth = "dds.sec.auth.builtin.PKI-DH.";
  const std::string access = "dds.sec.access.builtin.Access-Permissions.";
  set("dds.sec.auth.plugin", "builtin.PKI-DH");
  set(auth + "identity_ca", "file://" + f.identity_ca);
  set(auth + "identity_certificate", "file://" + f.certificate);
  set(auth + "private_key", "file://" + f.private_key);
  if (!f.crl.empty()) set(auth + "identity_crl", "file://" + f.crl);
  set("dds.sec.access.plugin", "builtin.Access-Permissions");
  set(access + "permissions_ca", "file://" + f.permissions_ca);
  set(access + "governance", "file://" + f.governance);
  set(access + "permissions", "file://" + f.permissions);
  set("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
}

// A writer's GUID as the SampleInfo's publication_handle carries it.
std::string handle_key(const eprosima::fastrtps::rtps::InstanceHandle_t& h) {
  const eprosima::fastrtps::rtps::octet* bytes = h.value;
  return std::string(reinterpret_cast<const char*>(bytes), 16);
}

// Fast DDS logs to stdout by default, from its own threads, so a log line can land in the middle
// of a program's output (a `--json` document, a READY line). Send all of it to stderr instead,
// as Cyclone does, once per process.
void log_to_stderr() {
  static std::once_flag once;
  std::call_once(once, [] {
    auto consumer = std::make_unique<dds::StdoutErrConsumer>();
    consumer->stderr_threshold(dds::Log::Kind::Info);
    dds::Log::ClearConsumers();
    dds::Log::RegisterConsumer(std::move(consumer));
  });
}

class FastParticipant : private dds::DomainParticipantListener {
 public:
  explicit FastParticipant(const Config& config)
      : base_(config.partition), identity_(config.identity), secured_(!config.security_dir.empty()) {
    log_to_stderr();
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
    if (!config.security_dir.empty()) add_security(config, qos);
    participant_ = factory->create_participant(static_cast<dds::DomainId_t>(config.domain_id), qos, this,
                                               dds::StatusMask::none());
    if (participant_ == nullptr) {
      throw TransportError("Fast DDS: cannot create a participant on domain " +
                           std::to_string(config.domain_id) + " with profile '" + config.vendor_config + "'" +
                           (config.security_dir.empty() ? "" : " and the security material of '" + config.identity +
                                                                   "' in " + config.security_dir +
                                                                   " (permissions or governance rejected)"));
    }
    const auto publisher_in = [this](const std::string& partition) {
      dds::PublisherQos q = dds::PUBLISHER_QOS_DEFAULT;
      q.partition().push_back(partition.c_str());
      return participant_->create_publisher(q);
    };
    const auto subscriber_in = [this](const std::string& partition) {
      dds::SubscriberQos q = dds::SUBSCRIBER_QOS_DEFAULT;
      q.partition().push_back(partition.c_str());
      return participant_->create_subscriber(q);
    };
    publisher_ = publisher_in(config.partition);
    subscriber_ = subscriber_in(config.partition);
    sender_publisher_ = publisher_in(sender_partition(config.partition, config.identity));
    senders_subscriber_ = subscriber_in(senders_partition(config.partition));
    if (publisher_ == nullptr || subscriber_ == nullptr || sender_publisher_ == nullptr ||
        senders_subscriber_ == nullptr) {
      participant_->delete_contained_entities();
      factory->delete_participant(participant_);
      throw TransportError("Fast DDS: cannot create publisher/subscriber for partition '" +
                           config.partition + "'");
    }
  }
  ~FastParticipant() {
    participant_->set_listener(nullptr);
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
  dds::Publisher* publisher(const TopicSpec& spec) { return spec.identified ? sender_publisher_ : publisher_; }
  dds::Subscriber* subscriber(const TopicSpec& spec) { return spec.identified ? senders_subscriber_ : subscriber_; }

  // What to add to an endpoint's refusal: secured, access control is the likely reason.
  std::string refusal() const {
    return secured_ ? " (DDS Security: the permissions of '" + identity_ + "' may not grant it)" : "";
  }

  // The identity of the writer of a sample on an identified topic; empty if none is known.
  std::string sender(const dds::SampleInfo& info) {
    const auto& prefix = participant_->guid().guidPrefix;
    const eprosima::fastrtps::rtps::octet* writer = info.publication_handle.value;
    if (std::equal(prefix.value, prefix.value + 12, writer)) return identity_;
    std::lock_guard lock(mutex_);
    auto it = senders_.find(handle_key(info.publication_handle));
    return it == senders_.end() ? std::string() : it->second;
  }

 private:
  // Remembers the sender identity of each discovered writer in a sender partition. Access control
  // has checked the partition against the writer's permissions before its data is delivered.
  void on_publisher_discovery(dds::DomainParticipant*, eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override {
    using Info = eprosima::fastrtps::rtps::WriterDiscoveryInfo;
    const std::string key = handle_key(eprosima::fastrtps::rtps::InstanceHandle_t(info.info.guid()));
    std::lock_guard lock(mutex_);
    if (info.status == Info::REMOVED_WRITER) {
      senders_.erase(key);
      return;
    }
    const auto names = info.info.m_qos.m_partition.names();
    std::optional<std::string> who;
    if (names.size() == 1) who = sender_of(base_, names[0]);
    if (who) {
      senders_[key] = *who;
    } else {
      senders_.erase(key);
    }
  }

  const std::string base_;
  const std::string identity_;
  const bool secured_;
  dds::DomainParticipant* participant_ = nullptr;
  dds::Publisher* publisher_ = nullptr;
  dds::Subscriber* subscriber_ = nullptr;
  dds::Publisher* sender_publisher_ = nullptr;     // in this identity's sender partition
  dds::Subscriber* senders_subscriber_ = nullptr;  // in every sender partition
  std::map<std::string, std::string> senders_;     // writer handle -> identity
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
    publisher_ = p_->publisher(spec);
    writer_ = publisher_->create_datawriter(t, q);
    if (writer_ == nullptr) throw TransportError("Fast DDS: cannot create a writer on '" + spec.name + "'" + p_->refusal());
  }
  ~FastWriter() override { publisher_->delete_datawriter(writer_); }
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
  dds::Publisher* publisher_ = nullptr;
  dds::DataWriter* writer_ = nullptr;
};

class FastReader : public RawReader, private dds::DataReaderListener {
 public:
  FastReader(std::shared_ptr<FastParticipant> p, const TopicSpec& spec, RawCallback callback)
      : p_(std::move(p)), ops_(*spec.ops), support_(type_support(spec.ops->id)), identified_(spec.identified),
        sample_(p_->type_for(spec)),
        wire_sample_(ops_.create()), callback_(std::move(callback)) {
    dds::Topic* t = p_->topic(spec);
    dds::DataReaderQos q = dds::DATAREADER_QOS_DEFAULT;
    apply_qos(spec, q);
    subscriber_ = p_->subscriber(spec);
    reader_ = subscriber_->create_datareader(t, q, this);
    if (reader_ == nullptr) throw TransportError("Fast DDS: cannot create a reader on '" + spec.name + "'" + p_->refusal());
  }
  ~FastReader() override {
    reader_->set_listener(nullptr);
    subscriber_->delete_datareader(reader_);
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
      callback_(wire_sample_, identified_ ? p_->sender(info) : std::string());
    }
  }

  std::shared_ptr<FastParticipant> p_;
  const WireOps& ops_;
  const FastTypeSupport& support_;
  const bool identified_;
  std::mutex mutex_;
  VendorSample sample_;
  void* wire_sample_;
  RawCallback callback_;
  dds::Subscriber* subscriber_ = nullptr;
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
