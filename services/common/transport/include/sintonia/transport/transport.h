#pragma once
// The narrow publish/subscribe interface every service uses. Backends: Fast DDS, Cyclone DDS, and an
// in-process bus for unit tests of pure logic. Vendor types, return codes and exceptions never leave
// the backend folders; services see only sintonia::wire structs.
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>

#include "sintonia/wire/types.h"

namespace sintonia::transport {

// QoS by message class, written once (the vendor settings: apply_qos in fast/, make_qos in cyclone/;
// in-process, kReply is volatile: matching is immediate there).
enum class QosClass {
  kState,              // reliable, transient-local, keep-last 1 per key: late joiners get the current value
  kStreamReliable,     // reliable, volatile, keep-all up to `depth` unacknowledged samples per key:
                       // a full history blocks the writer (back-pressure), up to 200 ms, then the write fails
  kStreamBestEffort,   // best effort, volatile, keep-last `depth` per key
  kCommand,            // reliable, volatile, keep-last `depth`: plant I/O (requests are kStreamReliable)
  kReply,              // reliable, transient-local, keep-last `depth` per key: replies, so that a
                       // requester whose reader the service's writer matched only after the reply
                       // was written still receives it (discovery is not symmetric in time)
};
std::string_view to_string(QosClass qos);

// Type-erased operations on one wire struct, so that backends can hold any of them.
struct WireOps {
  wire::TypeId id;
  std::string_view type_name;  // as registered on the wire, e.g. "sintonia::GainState"
  void* (*create)();
  void (*destroy)(void*);
  void (*copy)(const void* from, void* to);
  std::string (*key)(const void*);
};

template <class T>
const WireOps& wire_ops() {
  using Info = wire::TypeInfo<T>;
  static const WireOps ops{
      Info::kId, Info::kName, [] { return static_cast<void*>(new T()); },
      [](void* p) { delete static_cast<T*>(p); },
      [](const void* from, void* to) { *static_cast<T*>(to) = *static_cast<const T*>(from); },
      [](const void* p) { return Info::key(*static_cast<const T*>(p)); }};
  return ops;
}

struct TopicSpec {
  std::string name;
  const WireOps* ops = nullptr;
  QosClass qos = QosClass::kStreamReliable;
  int depth = 64;  // history per key for streams and commands (state always keeps 1)
  // Requests: each writer publishes in its own identity's partition (sender.h), and each sample
  // reaches the reader with the identity of the participant that wrote it.
  bool identified = false;
};

enum class Backend { kInproc, kFast, kCyclone };
std::string_view to_string(Backend backend);

struct Config {
  Backend backend = Backend::kFast;
  int domain_id = 0;              // 0..kMaxDomainId
  std::string partition = "sintonia";
  std::string vendor_config;      // Fast DDS XML profile file or Cyclone XML file; empty = the
                                  // loopback-only file shipped in deploy/
  std::string participant_name = "sintonia";
  // Who this participant is: the identity its requests go out under (sender.h) and, secured, the
  // name of its certificate, DIR/identities/NAME (deploy/security/README.md).
  std::string identity = "operator";
  std::string security_dir;  // DDS Security material; required on fast/cyclone unless insecure
  bool insecure = false;     // explicitly without DDS Security: anyone on the domain is trusted
};
inline constexpr int kMaxDomainId = 232;  // both vendors' port mapping (7400 + 250·d) ends there

// Thrown when a backend cannot start or a topic cannot be created. The message names the file or
// setting and the problem.
class TransportError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class RawWriter {
 public:
  virtual ~RawWriter() = default;
  // Publishes one sample (a wire struct of the topic's type). False when the backend refused it.
  virtual bool write(const void* sample) = 0;
  virtual int matched_readers() const = 0;
  // Waits until every matched reliable reader has acknowledged every sample written; false on
  // timeout. A writer deleted before that may take unacknowledged samples with it.
  virtual bool wait_for_acks(std::chrono::milliseconds timeout) = 0;
};

class RawReader {
 public:
  virtual ~RawReader() = default;
  virtual int matched_writers() const = 0;
};

// Called on a backend thread with a sample that lives only for the call. `sender` is the identity
// that wrote it on identified topics (proven by DDS Security when it is on), empty on the others.
using RawCallback = std::function<void(const void* sample, const std::string& sender)>;

class Transport {
 public:
  virtual ~Transport() = default;
  virtual std::unique_ptr<RawWriter> make_writer(const TopicSpec& spec) = 0;
  // The callback may run before make_reader returns (transient-local history).
  virtual std::unique_ptr<RawReader> make_reader(const TopicSpec& spec, RawCallback on_sample) = 0;
  virtual Backend backend() const = 0;
};

// Validates `config` and starts the backend. Throws TransportError naming the setting or file:
// fast and cyclone need security_dir (whose files are checked first, security.h) or insecure.
std::unique_ptr<Transport> make_transport(const Config& config);

// Parses a backend name: "fast", "cyclone" or "inproc". Throws TransportError otherwise.
Backend parse_backend(std::string_view name);

}  // namespace sintonia::transport
