#include "cyclone_transport.h"

#include <dds/dds.h>

#include <array>
#include <cstring>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>

#include "sintonia/transport/security.h"
#include "sintonia/transport/sender.h"
#include "sintonia/transport/topic_registry.h"
#include "cyclone_convert.h"

namespace sintonia::transport {
namespace {

struct CycloneTypeSupport {
  const dds_topic_descriptor_t* desc;
  void (*to_vendor)(const void* wire_sample, void* vendor_sample);
  void (*from_vendor)(const void* vendor_sample, void* wire_sample);
};

const CycloneTypeSupport& type_support(wire::TypeId id) {
  static const auto table = [] {
    std::array<CycloneTypeSupport, wire::kTypeCount> t{};
#define SINTONIA_CYCLONE_SUPPORT(W, V)                                                        \
  t[static_cast<int>(wire::TypeId::W)] = CycloneTypeSupport{                                 \
      &V##_desc,                                                                             \
      [](const void* w, void* v) {                                                           \
        cyclone_convert::convert(*static_cast<const wire::W*>(w), *static_cast<V*>(v));     \
      },                                                                                     \
      [](const void* v, void* w) {                                                           \
        cyclone_convert::convert(*static_cast<const V*>(v), *static_cast<wire::W*>(w));     \
      }};
    SINTONIA_FOR_EACH_WIRE_TYPE(SINTONIA_CYCLONE_SUPPORT)
#undef SINTONIA_CYCLONE_SUPPORT
    return t;
  }();
  return table[static_cast<int>(id)];
}

std::string error_text(dds_return_t rc) { return std::string(dds_strretcode(rc)); }

// Cyclone allows one domain object per id and process: share it between transports. Its security
// plugins then hold the first participant's identity for every participant of the domain (a
// second identity's topics are checked against the first one's permissions), so one process
// takes one identity per domain, and a transport with another one is refused.
class DomainTable {
 public:
  static DomainTable& instance() {
    static DomainTable table;
    return table;
  }
  // `who`: the identity and its material, or that the participant is not secured (any identity).
  void acquire(int domain_id, const std::string& config_file, const std::string& who) {
    std::lock_guard lock(mutex_);
    auto& entry = domains_[domain_id];
    if (entry.users > 0 && entry.who != who) {
      throw TransportError("Cyclone DDS: this process is already on domain " + std::to_string(domain_id) + " as " +
                           entry.who + "; Cyclone takes one identity per process and domain (asked: " + who + ")");
    }
    if (entry.users++ > 0) return;
    entry.who = who;
    std::ifstream in(config_file);
    if (!in) {
      domains_.erase(domain_id);
      throw TransportError("Cyclone DDS: cannot read configuration file '" + config_file + "'");
    }
    std::stringstream text;
    text << in.rdbuf();
    const dds_entity_t domain = dds_create_domain(static_cast<dds_domainid_t>(domain_id), text.str().c_str());
    if (domain < 0) {
      domains_.erase(domain_id);
      throw TransportError("Cyclone DDS: configuration file '" + config_file + "' rejected for domain " +
                           std::to_string(domain_id) + " (" + error_text(domain) +
                           "; Cyclone's log above names the element)");
    }
    entry.domain = domain;
  }
  void release(int domain_id) {
    std::lock_guard lock(mutex_);
    auto it = domains_.find(domain_id);
    if (it == domains_.end() || --it->second.users > 0) return;
    dds_delete(it->second.domain);
    domains_.erase(it);
  }

 private:
  struct Entry {
    dds_entity_t domain = 0;
    int users = 0;
    std::string who;  // the participants' identity, and whether secured
  };
  std::mutex mutex_;
  std::map<int, Entry> domains_;
};

dds_qos_t* make_qos(const TopicSpec& spec) {
  dds_qos_t* q = dds_create_qos();
  const bool state = spec.qos == QosClass::kState;
  const int depth = state ? 1 : spec.depth;
  dds_qset_reliability(q, spec.qos == QosClass::kStreamBestEffort ? DDS_RELIABILITY_BEST_EFFORT : DDS_RELIABILITY_RELIABLE,
                       DDS_MSECS(200));
  if (spec.qos == QosClass::kStreamReliable) {
    dds_qset_history(q, DDS_HISTORY_KEEP_ALL, 0);
    dds_qset_resource_limits(q, DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED, depth);
  } else {
    dds_qset_history(q, DDS_HISTORY_KEEP_LAST, depth);
  }
  if (state || spec.qos == QosClass::kReply) {
    dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
    // Late joiners are served from durability_service's history, not from `history`.
    dds_qset_durability_service(q, 0, DDS_HISTORY_KEEP_LAST, depth, DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED,
                                DDS_LENGTH_UNLIMITED);
  } else {
    dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
  }
  return q;
}

// The participant's QoS: with the standard plugins and the checked files (security.h) when secured.
dds_qos_t* participant_qos(const Config& config) {
  dds_qos_t* q = dds_create_qos();
  if (config.security_dir.empty()) return q;
  const SecurityFiles f = check_security(config.security_dir, config.identity);
  const auto set = [q](const char* name, const std::string& value) { dds_qset_prop(q, name, value.c_str()); };
  set("dds.sec.auth.library.path", "dds_security_auth");
  set("dds.sec.auth.library.init", "init_authentication");
  set("dds.sec.auth.library.finalize", "finalize_authentication");
  set("dds.sec.crypto.library.path", "dds_security_crypto");
  set("dds.sec.crypto.library.init", "init_crypto");
  set("dds.sec.crypto.library.finalize", "finalize_crypto");
  set("dds.sec.access.library.path", "dds_security_ac");
  set("dds.sec.access.library.init", "init_access_control");
  set("dds.sec.access.library.finalize", "finalize_access_control");
  set("dds.sec.auth.identity_ca", "file:" + f.identity_ca);
  set("dds.sec.auth.identity_certificate", "file:" + f.certificate);
  set("dds.sec.auth.private_key", "file:" + f.private_key);
  if (!f.crl.empty()) set("org.eclipse.cyclonedds.sec.auth.crl", "file:" + f.crl);
  set("dds.sec.access.permissions_ca", "file:" + f.permissions_ca);
  set("dds.sec.access.governance", "file:" + f.governance);
  set("dds.sec.access.permissions", "file:" + f.permissions);
  return q;
}

class CycloneParticipant {
 public:
  explicit CycloneParticipant(const Config& config) : domain_id_(config.domain_id), base_(config.partition) {
    dds_qos_t* pq = participant_qos(config);  // throws before anything is acquired
    DomainTable::instance().acquire(domain_id_, config.vendor_config,
                                    config.security_dir.empty()
                                        ? std::string("a participant without DDS Security")
                                        : "'" + config.identity + "' secured by " + config.security_dir);
    participant_ = dds_create_participant(static_cast<dds_domainid_t>(domain_id_), pq, nullptr);
    dds_delete_qos(pq);
    if (participant_ < 0) {
      DomainTable::instance().release(domain_id_);
      throw TransportError("Cyclone DDS: cannot create a participant on domain " + std::to_string(domain_id_) +
                           " (" + error_text(participant_) + ")" +
                           (config.security_dir.empty() ? "" : "; the security material of '" + config.identity +
                                                                   "' in " + config.security_dir +
                                                                   " was rejected (Cyclone's log above says why)"));
    }
    const auto in = [this](const std::string& partition, bool publisher) {
      dds_qos_t* q = dds_create_qos();
      dds_qset_partition1(q, partition.c_str());
      const dds_entity_t e = publisher ? dds_create_publisher(participant_, q, nullptr)
                                       : dds_create_subscriber(participant_, q, nullptr);
      dds_delete_qos(q);
      return e;
    };
    publisher_ = in(config.partition, true);
    subscriber_ = in(config.partition, false);
    sender_publisher_ = in(sender_partition(config.partition, config.identity), true);
    senders_subscriber_ = in(senders_partition(config.partition), false);
    if (publisher_ < 0 || subscriber_ < 0 || sender_publisher_ < 0 || senders_subscriber_ < 0) {
      dds_delete(participant_);
      DomainTable::instance().release(domain_id_);
      throw TransportError("Cyclone DDS: cannot create publisher/subscriber for partition '" + config.partition + "'");
    }
  }
  ~CycloneParticipant() {
    dds_delete(participant_);
    DomainTable::instance().release(domain_id_);
  }
  dds_entity_t topic(const TopicSpec& spec) {
    registry_.check(spec);
    std::lock_guard lock(mutex_);
    auto it = topics_.find(spec.name);
    if (it != topics_.end()) return it->second;
    const dds_entity_t t = dds_create_topic(participant_, type_support(spec.ops->id).desc, spec.name.c_str(), nullptr, nullptr);
    if (t < 0) throw TransportError("Cyclone DDS: cannot create topic '" + spec.name + "' (" + error_text(t) + ")");
    topics_[spec.name] = t;
    return t;
  }
  dds_entity_t publisher(const TopicSpec& spec) const { return spec.identified ? sender_publisher_ : publisher_; }
  dds_entity_t subscriber(const TopicSpec& spec) const { return spec.identified ? senders_subscriber_ : subscriber_; }
  const std::string& base() const { return base_; }

 private:
  int domain_id_;
  const std::string base_;
  dds_entity_t participant_ = 0;
  dds_entity_t publisher_ = 0;
  dds_entity_t subscriber_ = 0;
  dds_entity_t sender_publisher_ = 0;    // in this identity's sender partition
  dds_entity_t senders_subscriber_ = 0;  // in every sender partition
  TopicRegistry registry_;
  std::mutex mutex_;
  std::map<std::string, dds_entity_t> topics_;
};

class CycloneWriter : public RawWriter {
 public:
  CycloneWriter(std::shared_ptr<CycloneParticipant> p, const TopicSpec& spec)
      : p_(std::move(p)), support_(type_support(spec.ops->id)), sample_(dds_alloc(support_.desc->m_size)) {
    const dds_entity_t t = p_->topic(spec);
    dds_qos_t* q = make_qos(spec);
    writer_ = dds_create_writer(p_->publisher(spec), t, q, nullptr);
    dds_delete_qos(q);
    if (writer_ < 0) {
      dds_free(sample_);
      throw TransportError("Cyclone DDS: cannot create a writer on '" + spec.name + "' (" + error_text(writer_) + ")");
    }
  }
  ~CycloneWriter() override {
    dds_delete(writer_);
    dds_free(sample_);
  }
  bool write(const void* sample) override {
    std::lock_guard lock(mutex_);
    support_.to_vendor(sample, sample_);
    const dds_return_t rc = dds_write(writer_, sample_);
    dds_sample_free(sample_, support_.desc, DDS_FREE_CONTENTS);
    std::memset(sample_, 0, support_.desc->m_size);
    return rc == DDS_RETCODE_OK;
  }
  bool wait_for_acks(std::chrono::milliseconds timeout) override {
    return dds_wait_for_acks(writer_, DDS_MSECS(timeout.count())) == DDS_RETCODE_OK;
  }
  int matched_readers() const override {
    dds_publication_matched_status_t status{};
    dds_get_publication_matched_status(writer_, &status);
    return static_cast<int>(status.current_count);
  }

 private:
  std::shared_ptr<CycloneParticipant> p_;
  const CycloneTypeSupport& support_;
  std::mutex mutex_;  // guards sample_, the conversion buffer
  void* sample_;
  dds_entity_t writer_ = 0;
};

class CycloneReader : public RawReader {
 public:
  CycloneReader(std::shared_ptr<CycloneParticipant> p, const TopicSpec& spec, RawCallback callback)
      : p_(std::move(p)), ops_(*spec.ops), support_(type_support(spec.ops->id)), identified_(spec.identified),
        wire_sample_(ops_.create()), callback_(std::move(callback)) {
    const dds_entity_t t = p_->topic(spec);
    dds_qos_t* q = make_qos(spec);
    dds_listener_t* listener = dds_create_listener(this);
    dds_lset_data_available(listener, &CycloneReader::on_data_available);
    reader_ = dds_create_reader(p_->subscriber(spec), t, q, listener);
    dds_delete_listener(listener);
    dds_delete_qos(q);
    if (reader_ < 0) {
      ops_.destroy(wire_sample_);
      throw TransportError("Cyclone DDS: cannot create a reader on '" + spec.name + "' (" + error_text(reader_) + ")");
    }
  }
  ~CycloneReader() override {
    dds_delete(reader_);  // returns after any listener call in progress
    ops_.destroy(wire_sample_);
  }
  int matched_writers() const override {
    dds_subscription_matched_status_t status{};
    dds_get_subscription_matched_status(reader_, &status);
    return static_cast<int>(status.current_count);
  }

 private:
  static void on_data_available(dds_entity_t reader, void* arg) {
    static_cast<CycloneReader*>(arg)->drain(reader);
  }
  void drain(dds_entity_t reader) {
    constexpr int kBatch = 32;
    std::lock_guard lock(mutex_);
    for (;;) {
      std::array<void*, kBatch> samples{};
      std::array<dds_sample_info_t, kBatch> infos{};
      const int32_t n = dds_take(reader, samples.data(), infos.data(), kBatch, kBatch);
      if (n <= 0) return;
      for (int32_t i = 0; i < n; ++i) {
        if (!infos[i].valid_data) continue;
        support_.from_vendor(samples[i], wire_sample_);
        callback_(wire_sample_, identified_ ? sender(reader, infos[i].publication_handle) : std::string());
      }
      dds_return_loan(reader, samples.data(), n);
    }
  }

  // The identity of a matched writer in a sender partition (access control has checked the
  // partition against its permissions), remembered per writer; empty if it is not in one.
  std::string sender(dds_entity_t reader, dds_instance_handle_t writer) {
    auto it = senders_.find(writer);
    if (it != senders_.end()) return it->second;
    std::string who;
    if (dds_builtintopic_endpoint_t* ep = dds_get_matched_publication_data(reader, writer)) {
      uint32_t n = 0;
      char** names = nullptr;
      if (dds_qget_partition(ep->qos, &n, &names)) {
        if (n == 1) who = sender_of(p_->base(), names[0]).value_or("");
        for (uint32_t k = 0; k < n; ++k) dds_free(names[k]);
        dds_free(names);
      }
      dds_builtintopic_free_endpoint(ep);
    }
    if (senders_.size() >= kSendersRemembered) senders_.clear();
    senders_[writer] = who;
    return who;
  }
  static constexpr std::size_t kSendersRemembered = 4096;

  std::shared_ptr<CycloneParticipant> p_;
  const WireOps& ops_;
  const CycloneTypeSupport& support_;
  const bool identified_;
  std::map<dds_instance_handle_t, std::string> senders_;  // guarded by mutex_
  std::mutex mutex_;
  void* wire_sample_;
  RawCallback callback_;
  dds_entity_t reader_ = 0;
};

class CycloneTransport : public Transport {
 public:
  explicit CycloneTransport(const Config& config) : p_(std::make_shared<CycloneParticipant>(config)) {}
  std::unique_ptr<RawWriter> make_writer(const TopicSpec& spec) override {
    return std::make_unique<CycloneWriter>(p_, spec);
  }
  std::unique_ptr<RawReader> make_reader(const TopicSpec& spec, RawCallback on_sample) override {
    return std::make_unique<CycloneReader>(p_, spec, std::move(on_sample));
  }
  Backend backend() const override { return Backend::kCyclone; }

 private:
  std::shared_ptr<CycloneParticipant> p_;
};

}  // namespace

std::unique_ptr<Transport> make_cyclone_transport(const Config& config) {
  return std::make_unique<CycloneTransport>(config);
}

}  // namespace sintonia::transport
