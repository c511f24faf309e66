#pragma once
// Process-level harness for the loop tests: a plantsim and a controller daemon as child processes
// on a leased DDS domain and a unique partition, plus a test-side participant that records the
// SampleBatch stream and talks to the gains and experiment services.
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "domain.h"
#include "process.h"
#include "security_flags.h"
#include "sintonia/transport/request_reply.h"
#include "sintonia/transport/topics.h"

namespace sintonia::testing::loops {

using namespace std::chrono_literals;
namespace st = sintonia::transport;

inline std::string plantsim_bin() { return PLANTSIM_BIN; }
inline std::string controller_bin() { return CONTROLLER_BIN; }

// A temporary directory removed with the object.
class TempDir {
 public:
  TempDir() {
    char tmpl[] = "/tmp/sintonia-loops-XXXXXX";
    path_ = mkdtemp(tmpl);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  const std::string& path() const { return path_; }
  std::string write(const std::string& name, const std::string& text) const {
    const std::string p = path_ + "/" + name;
    std::ofstream(p) << text;
    return p;
  }

 private:
  std::string path_;
};

// One level's samples, indexed by seq (the controller numbers them per level from 0).
struct LevelTrace {
  std::vector<double> reference, measurement, control;
  std::vector<std::uint64_t> version;
  std::vector<std::int64_t> step;
  std::vector<std::string> experiment;
  std::vector<bool> present;
  std::vector<bool> switched_off;  // SampleBatch.switched_off of the sample's batch
  std::size_t batches = 0;
  std::size_t size() const { return reference.size(); }
  bool complete() const { return first_missing() == present.size(); }
  // The first sequence number not received (size() when none is missing).
  std::size_t first_missing() const {
    std::size_t k = 0;
    while (k < present.size() && present[k]) ++k;
    return k;
  }
};

// Records every SampleBatch, keyed by "<asset>/<loop>".
class SampleRecorder {
 public:
  explicit SampleRecorder(st::Transport& t)
      : sub_(t, st::topics::loop_samples(), [this](const wire::SampleBatch& b) { add(b); }) {}
  std::map<std::string, LevelTrace> traces() {
    std::lock_guard lock(mutex_);
    return traces_;
  }
  std::size_t batches() {
    std::lock_guard lock(mutex_);
    std::size_t n = 0;
    for (auto& [k, t] : traces_) n += t.batches;
    return n;
  }
  std::size_t samples(const std::string& key) {
    std::lock_guard lock(mutex_);
    auto it = traces_.find(key);
    std::size_t n = 0;
    if (it != traces_.end()) {
      for (bool p : it->second.present) n += p ? 1 : 0;
    }
    return n;
  }
  bool wait_for_writer(std::chrono::milliseconds timeout) { return sub_.wait_for_writers(1, timeout); }

 private:
  void add(const wire::SampleBatch& b) {
    std::lock_guard lock(mutex_);
    LevelTrace& t = traces_[b.asset_id + "/" + b.loop_id];
    ++t.batches;
    const std::size_t end = b.first_seq + b.reference.size();
    if (t.size() < end) {
      t.reference.resize(end);
      t.measurement.resize(end);
      t.control.resize(end);
      t.version.resize(end);
      t.step.resize(end);
      t.experiment.resize(end);
      t.present.resize(end, false);
      t.switched_off.resize(end, false);
    }
    for (std::size_t i = 0; i < b.reference.size(); ++i) {
      const std::size_t s = b.first_seq + i;
      t.reference[s] = b.reference[i];
      t.measurement[s] = b.measurement[i];
      t.control[s] = b.control[i];
      t.version[s] = b.gain_version;
      t.step[s] = b.first_step + static_cast<std::int64_t>(i);
      t.experiment[s] = b.experiment_id;
      t.present[s] = true;
      t.switched_off[s] = b.switched_off;
    }
  }
  std::mutex mutex_;
  std::map<std::string, LevelTrace> traces_;
  st::Subscription<wire::SampleBatch> sub_;
};

// The recorded trace of one level equals the in-process twin's, sample for sample.
inline void expect_same_trace(const std::string& key, const LevelTrace& got, const LevelTrace& want) {
  ASSERT_EQ(got.size(), want.size()) << key;
  ASSERT_TRUE(got.complete()) << key << ": a sample batch is missing (first_seq gap): first missing seq "
                              << got.first_missing() << " of " << got.size();
  for (std::size_t k = 0; k < want.size(); ++k) {
    // Same code, same inputs, same order of operations: bit-for-bit equal.
    ASSERT_EQ(got.step[k], want.step[k]) << key << " seq " << k;
    ASSERT_EQ(got.reference[k], want.reference[k]) << key << " step " << k;
    ASSERT_EQ(got.measurement[k], want.measurement[k]) << key << " step " << k;
    ASSERT_EQ(got.control[k], want.control[k]) << key << " step " << k;
    ASSERT_EQ(got.version[k], want.version[k]) << key << " step " << k;
  }
}

struct Fleet {
  DomainLease lease;
  std::string partition = "loops-" + std::to_string(getpid()) + "-" + std::to_string(counter()++);
  std::string config_path;
  // DDS Security material for every process (tests/e2e/tuner/security_e2e_test.cc); empty: --insecure.
  // The daemons take their role's identity, the CLI "operator".
  std::string security;

  static int& counter() {
    static int n = 0;
    return n;
  }
  std::vector<std::string> transport_args(const std::string& vendor) const {
    std::vector<std::string> args{"--vendor", vendor, "--domain", std::to_string(lease.id()), "--partition", partition};
    for (auto& f : security_flags(security)) args.push_back(f);
    return args;
  }
  std::unique_ptr<ChildProcess> plantsim(const std::string& vendor, std::vector<std::string> extra) const {
    std::vector<std::string> argv{plantsim_bin(), "--config", config_path};
    for (auto& a : transport_args(vendor)) argv.push_back(a);
    for (auto& a : extra) argv.push_back(a);
    return std::make_unique<ChildProcess>(argv);
  }
  std::unique_ptr<ChildProcess> controller(const std::string& vendor, std::vector<std::string> extra = {}) const {
    std::vector<std::string> argv{controller_bin(), "--config", config_path};
    for (auto& a : transport_args(vendor)) argv.push_back(a);
    for (auto& a : extra) argv.push_back(a);
    return std::make_unique<ChildProcess>(argv);
  }
  // The test's own participant, as `identity` (the requester the daemons see); secured, the
  // identity's certificate in `security` (`insecure` forces an unsecured one).
  std::unique_ptr<st::Transport> participant(const std::string& vendor, const std::string& identity = "loops-test",
                                             bool insecure = false) const {
    st::Config c;
    c.backend = st::parse_backend(vendor);
    c.domain_id = lease.id();
    c.partition = partition;
    c.participant_name = identity;
    c.identity = identity;
    c.insecure = insecure || security.empty();
    if (!c.insecure) c.security_dir = security;
    return st::make_transport(c);
  }
};

inline bool wait_for_output(const ChildProcess& p, const std::string& text, std::chrono::milliseconds timeout) {
  return st::wait_until([&] { return p.out().find(text) != std::string::npos; }, timeout);
}

// Waits until the controller's heartbeat says its sample writer (and, with `events`, its
// experiment event writer) has matched `readers` readers. A reader that has matched the writer is
// not enough: what is written before the writer matched the reader never reaches it (volatile),
// so a test that must see every batch or marker waits for this.
inline bool wait_for_sample_readers(st::Transport& t, int readers, std::chrono::milliseconds timeout,
                                    bool events = false) {
  std::atomic<int> samples{0}, markers{0};
  st::Subscription<wire::Heartbeat> beats(t, st::topics::heartbeats(), [&](const wire::Heartbeat& h) {
    if (h.service_kind != "controller") return;
    for (const auto& c : h.counters) {
      if (c.name == "sample_readers") samples = static_cast<int>(c.value);
      if (c.name == "event_readers") markers = static_cast<int>(c.value);
    }
  });
  return st::wait_until([&] { return samples.load() >= readers && (!events || markers.load() >= readers); }, timeout);
}

inline std::string next_request_id() {
  static std::atomic<int> n{0};
  return "req-" + std::to_string(getpid()) + "-" + std::to_string(n++);
}

// Wire gain request helpers.
inline wire::GainRequest stage_request(const std::string& asset, const std::string& loop, std::vector<double> values,
                                       std::uint64_t expected) {
  wire::GainRequest r;
  r.req.request_id = next_request_id();
  r.req.requester = "loops-test";
  r.asset_id = asset;
  r.loop_id = loop;
  r.action = wire::GainAction::GAIN_STAGE;
  r.gains.asset_id = asset;
  r.gains.loop_id = loop;
  r.gains.values = std::move(values);
  r.expected_version = expected;
  return r;
}

// A commit names the staged set it commits: the stage reply's staged_version and staged_hash
// (none when `staged` is left out).
inline wire::GainRequest commit_request(const std::string& asset, const std::string& loop, std::uint64_t expected,
                                        const wire::GainReply& staged = {}) {
  wire::GainRequest r;
  r.req.request_id = next_request_id();
  r.req.requester = "loops-test";
  r.asset_id = asset;
  r.loop_id = loop;
  r.action = wire::GainAction::GAIN_COMMIT;
  r.gains.asset_id = asset;
  r.gains.loop_id = loop;
  r.gains.version = staged.staged_version;
  r.gains.hash = staged.staged_hash;
  r.expected_version = expected;
  return r;
}

using GainClient = st::Requester<wire::GainRequest, wire::GainReply>;
using ExperimentClient = st::Requester<wire::ExperimentCommand, wire::ExperimentAck>;

// The latest GainState per "<asset>/<loop>" (transient-local: a new one sees the live state).
class GainStateWatch {
 public:
  explicit GainStateWatch(st::Transport& t)
      : sub_(t, st::topics::gain_state(), [this](const wire::GainState& g) {
          std::lock_guard lock(mutex_);
          latest_[g.asset_id + "/" + g.loop_id] = g;
          ++count_;
        }) {}
  std::optional<wire::GainState> get(const std::string& key) {
    std::lock_guard lock(mutex_);
    auto it = latest_.find(key);
    if (it == latest_.end()) return std::nullopt;
    return it->second;
  }
  std::size_t count() {
    std::lock_guard lock(mutex_);
    return count_;
  }

 private:
  std::mutex mutex_;
  std::map<std::string, wire::GainState> latest_;
  std::size_t count_ = 0;
  st::Subscription<wire::GainState> sub_;
};

}  // namespace sintonia::testing::loops
