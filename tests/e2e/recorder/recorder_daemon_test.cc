// The recorder daemon over real DDS, as a separate process: what the loops publish is what the file
// holds, sample for sample (checked by our reader and by npm's @mcap/core); datasets are served by
// experiment id with their loss figures, so the tuner can refuse one with gaps, and travel over DDS
// in chunks; the recorder waits for an experiment's last sample before it answers; bad requests
// get a reason; SIGTERM closes the files cleanly.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <thread>

#include "domain.h"
#include "expected_json.h"
#include "notify_socket.h"
#include "process.h"
#include "sintonia/recorder/dataset_client.h"
#include "sintonia/recorder/posix_file.h"
#include "sintonia/recorder/recording_reader.h"
#include "sintonia/transport/topics.h"

namespace sintonia::recorder {
namespace {

namespace fs = std::filesystem;
namespace st = sintonia::transport;
using namespace std::chrono_literals;

constexpr double kTs = 0.001;
constexpr std::int64_t kStart = 1'700'000'000'000'000'000;

std::int64_t stamp(std::uint64_t seq) { return kStart + static_cast<std::int64_t>(seq) * 1'000'000; }

wire::SampleBatch batch(std::uint64_t first, std::size_t n, const std::string& experiment) {
  wire::SampleBatch b;
  b.asset_id = "quad-1";
  b.loop_id = "rate";
  b.first_seq = first;
  b.first_step = static_cast<std::int64_t>(first);
  b.first_stamp_ns = stamp(first);
  b.ts_s = kTs;
  b.gain_version = 1;
  b.experiment_id = experiment;
  for (std::size_t i = 0; i < n; ++i) {
    const double k = static_cast<double>(first + i);
    b.reference.push_back(std::sin(0.01 * k));
    b.measurement.push_back(0.9 * std::sin(0.01 * k - 0.1));
    b.control.push_back(0.04 * std::cos(0.01 * k));
    b.schedule.push_back(0.0);
  }
  return b;
}

wire::ExperimentEvent marker(const std::string& id, wire::ExperimentPhase phase, std::int64_t step) {
  wire::ExperimentEvent e;
  e.asset_id = "quad-1";
  e.loop_id = "rate";
  e.experiment_id = id;
  e.phase = phase;
  e.step = step;
  e.stamp_ns = stamp(static_cast<std::uint64_t>(step));
  return e;
}

class RecorderDaemon : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("sintonia-recorder-" + std::to_string(getpid()) + "-" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::unique_ptr<sintonia::testing::ChildProcess> start_recorder(const std::string& vendor) {
    return std::make_unique<sintonia::testing::ChildProcess>(std::vector<std::string>{
        SINTONIA_RECORDER_BIN, "--output", (dir_ / "rec").string(), "--vendor", vendor, "--domain",
        std::to_string(lease_.id()), "--partition", partition(), "--sync", "inline", "--chunk-flush-ms", "200", "--insecure"});
  }
  std::unique_ptr<st::Transport> client(const std::string& vendor) {
    st::Config c;
    c.backend = st::parse_backend(vendor);
    c.domain_id = lease_.id();
    c.partition = partition();
    c.identity = "test";
    c.insecure = true;
    return st::make_transport(c);
  }
  std::string partition() const { return "rec-" + std::to_string(getpid()); }

  void run(const std::string& recorder_vendor, const std::string& client_vendor);

  sintonia::testing::DomainLease lease_;
  fs::path dir_;
};

void RecorderDaemon::run(const std::string& recorder_vendor, const std::string& client_vendor) {
  auto recorder = start_recorder(recorder_vendor);
  auto t = client(client_vendor);
  st::Writer<wire::SampleBatch> samples(*t, st::topics::loop_samples());
  st::Writer<wire::ExperimentEvent> events(*t, st::topics::experiment_events());
  DatasetClient datasets(*t);
  ASSERT_TRUE(samples.wait_for_readers(1, 20s)) << recorder->err();
  ASSERT_TRUE(events.wait_for_readers(1, 20s));
  ASSERT_TRUE(datasets.wait_for_service(20s));
  std::this_thread::sleep_for(1s);  // cross-vendor matching settles after the first match

  // exp-1: 1000 samples in 10 batches, no loss. exp-2: 300 samples with seqs 1100..1199 missing.
  events.write(marker("exp-1", wire::ExperimentPhase::EXPERIMENT_STARTED, 0));
  for (std::uint64_t s = 0; s < 1000; s += 100) ASSERT_TRUE(samples.write(batch(s, 100, "exp-1")));
  events.write(marker("exp-1", wire::ExperimentPhase::EXPERIMENT_FINISHED, 999));
  events.write(marker("exp-2", wire::ExperimentPhase::EXPERIMENT_STARTED, 1000));
  samples.write(batch(1000, 100, "exp-2"));
  samples.write(batch(1200, 100, "exp-2"));
  events.write(marker("exp-2", wire::ExperimentPhase::EXPERIMENT_FINISHED, 1299));
  std::this_thread::sleep_for(500ms);  // events and samples travel on different topics

  std::map<std::string, mcap::Bytes> received;  // the dataset files, by request id
  auto ask = [&](const std::string& id, const std::string& experiment, const std::string& loop = "rate",
                 double wait_s = 5.0) -> std::optional<wire::DatasetReply> {
    wire::DatasetRequest r;
    r.req.request_id = id;
    r.req.requester = "test";
    r.asset_id = "quad-1";
    r.loop_id = loop;
    r.experiment_id = experiment;
    r.wait_s = wait_s;
    std::string error;
    auto got = datasets.fetch(r, 20s, error);
    if (!got) {
      ADD_FAILURE() << id << ": " << error;
      return std::nullopt;
    }
    received[id] = got->file;
    return got->reply;
  };

  auto full = ask("ds-1", "exp-1");
  ASSERT_TRUE(full) << recorder->err();
  EXPECT_EQ(full->rep.status, wire::ReplyStatus::STATUS_OK) << full->rep.reason;
  EXPECT_EQ(full->outcome, "FINISHED");
  EXPECT_EQ(full->expected_samples, 1000u);
  EXPECT_EQ(full->received_samples, 1000u);
  EXPECT_EQ(full->missing_samples, 0u);
  EXPECT_TRUE(full->gaps.empty());
  EXPECT_TRUE(full->end_seen);
  EXPECT_GT(full->chunk_count, 1u);  // 1000 samples are more than one chunk
  // The dataset file holds exactly what was published, sample for sample.
  mcap::Bytes bytes = received["ds-1"];
  std::string error;
  auto loops = load_loops({mcap::ByteView(bytes)});
  ASSERT_EQ(loops.count("quad-1/rate"), 1u);
  const auto& rows = loops["quad-1/rate"].samples;
  ASSERT_EQ(rows.size(), 1000u);
  for (std::uint64_t s = 0; s < 1000; s += 100) {
    const auto b = batch(s, 100, "exp-1");
    for (std::size_t i = 0; i < 100; ++i) {
      const auto& r = rows[s + i];
      ASSERT_EQ(r.seq, s + i);
      ASSERT_EQ(r.stamp_ns, stamp(s + i));
      ASSERT_EQ(r.reference, b.reference[i]);
      ASSERT_EQ(r.measurement, b.measurement[i]);
      ASSERT_EQ(r.control, b.control[i]);
      ASSERT_EQ(r.experiment_id, "exp-1");
    }
  }

  // A file in the loop's directory that does not parse (a flipped header, a 0-byte leftover) is
  // moved aside and never blocks the loop's datasets.
  const fs::path loop_dir = dir_ / "rec" / "quad-1" / "rate";
  std::ofstream(loop_dir / "0000000000000000001_0000.mcap") << "not an mcap file";
  auto despite = ask("ds-8", "exp-1");
  ASSERT_TRUE(despite);
  EXPECT_EQ(despite->rep.status, wire::ReplyStatus::STATUS_OK) << despite->rep.reason;
  EXPECT_EQ(despite->received_samples, 1000u);
  EXPECT_FALSE(fs::exists(loop_dir / "0000000000000000001_0000.mcap"));
  EXPECT_TRUE(fs::exists(loop_dir / "0000000000000000001_0000.mcap.quarantined"));

  auto gappy = ask("ds-2", "exp-2");
  ASSERT_TRUE(gappy);
  EXPECT_EQ(gappy->rep.status, wire::ReplyStatus::STATUS_OK) << gappy->rep.reason;
  EXPECT_EQ(gappy->expected_samples, 300u);
  EXPECT_EQ(gappy->received_samples, 200u);
  EXPECT_EQ(gappy->missing_samples, 100u);
  ASSERT_EQ(gappy->gaps.size(), 1u);
  EXPECT_EQ(gappy->gaps[0].first_seq, 1100u);
  EXPECT_EQ(gappy->gaps[0].count, 100u);

  auto unknown_exp = ask("ds-3", "exp-404");
  ASSERT_TRUE(unknown_exp);
  EXPECT_EQ(unknown_exp->rep.status, wire::ReplyStatus::STATUS_REJECTED);
  EXPECT_NE(unknown_exp->rep.reason.find("exp-404"), std::string::npos) << unknown_exp->rep.reason;
  auto unknown_loop = ask("ds-4", "exp-1", "yaw");
  ASSERT_TRUE(unknown_loop);
  EXPECT_EQ(unknown_loop->rep.status, wire::ReplyStatus::STATUS_NOT_FOUND) << unknown_loop->rep.reason;
  auto bad_loop = ask("ds-5", "exp-1", "../rate");
  ASSERT_TRUE(bad_loop);
  EXPECT_EQ(bad_loop->rep.status, wire::ReplyStatus::STATUS_INVALID) << bad_loop->rep.reason;

  // exp-3's end marker comes before its last batch (they travel on different streams, and over a
  // slow link the tail can be seconds late): the recorder waits for the tail before it answers.
  events.write(marker("exp-3", wire::ExperimentPhase::EXPERIMENT_STARTED, 1300));
  samples.write(batch(1300, 100, "exp-3"));
  events.write(marker("exp-3", wire::ExperimentPhase::EXPERIMENT_FINISHED, 1499));
  std::thread late([&] {
    std::this_thread::sleep_for(1500ms);
    samples.write(batch(1400, 100, "exp-3"));
  });
  const auto asked = std::chrono::steady_clock::now();
  auto tail = ask("ds-6", "exp-3");
  const auto waited = std::chrono::steady_clock::now() - asked;
  late.join();
  ASSERT_TRUE(tail);
  EXPECT_EQ(tail->rep.status, wire::ReplyStatus::STATUS_OK) << tail->rep.reason;
  EXPECT_TRUE(tail->end_seen);
  EXPECT_EQ(tail->received_samples, 200u);
  EXPECT_EQ(tail->missing_samples, 0u);
  EXPECT_GE(waited, 1s);
  // exp-4's last batch never comes: after its wait the recorder answers with what it has, says
  // the end was not seen, and counts the tail as missing.
  events.write(marker("exp-4", wire::ExperimentPhase::EXPERIMENT_STARTED, 1500));
  samples.write(batch(1500, 100, "exp-4"));
  events.write(marker("exp-4", wire::ExperimentPhase::EXPERIMENT_FINISHED, 1699));
  std::this_thread::sleep_for(500ms);
  auto cut = ask("ds-7", "exp-4", "rate", 1.0);
  ASSERT_TRUE(cut);
  EXPECT_EQ(cut->rep.status, wire::ReplyStatus::STATUS_OK) << cut->rep.reason;
  EXPECT_FALSE(cut->end_seen);
  EXPECT_EQ(cut->received_samples, 100u);
  EXPECT_EQ(cut->missing_samples, 100u);

  // SIGTERM: exit 0, and the recording is a complete MCAP file (summary, footer, CRCs).
  EXPECT_EQ(recorder->stop(10s), 0) << recorder->err();
  std::vector<fs::path> files;
  for (auto& e : fs::directory_iterator(loop_dir)) {
    if (e.path().extension() == ".mcap") files.push_back(e.path());
  }
  ASSERT_EQ(files.size(), 1u);
  ASSERT_TRUE(read_file(files[0].string(), bytes, error)) << error;
  const FileInfo info = inspect_file(bytes);
  EXPECT_TRUE(info.scan.complete) << info.scan.problem;
  EXPECT_EQ(info.index_problem, "");
  EXPECT_TRUE(info.has_gaps());  // exp-2's hole is recorded in the file itself

  // The independent reader sees the same exp-1 samples (dataset file), compared field by field.
  const fs::path check = dir_ / "check";
  fs::create_directories(check / "expected");
  fs::create_directories(check / "ds");
  std::ofstream(check / "ds" / "ds-1.mcap", std::ios::binary)
      .write(reinterpret_cast<const char*>(received["ds-1"].data()), static_cast<std::streamsize>(received["ds-1"].size()));
  std::vector<testing::ExpectedMessage> expected;
  expected.push_back(testing::expect_experiment(wire::ExperimentEvent{"quad-1", "rate", "exp-1", wire::ExperimentPhase::EXPERIMENT_STARTED, 0, stamp(0), ""}));
  for (std::uint64_t s = 0; s < 1000; s += 100) {
    const auto b = batch(s, 100, "exp-1");
    for (std::size_t i = 0; i < 100; ++i) {
      SampleRow r;
      r.seq = s + i;
      r.step = static_cast<std::int64_t>(s + i);
      r.stamp_ns = stamp(s + i);
      r.ts_s = kTs;
      r.gain_version = 1;
      r.experiment_id = "exp-1";
      r.reference = b.reference[i];
      r.measurement = b.measurement[i];
      r.control = b.control[i];
      expected.push_back(testing::expect_sample("quad-1", "rate", r));
    }
  }
  expected.push_back(testing::expect_experiment(wire::ExperimentEvent{"quad-1", "rate", "exp-1", wire::ExperimentPhase::EXPERIMENT_FINISHED, 999, stamp(999), ""}));
  std::ofstream(check / "expected" / "ds-1.json") << testing::expected_loop_json("ds", "quad-1", "rate", 1, expected);
  sintonia::testing::ChildProcess node({SINTONIA_NODE, SINTONIA_MCAP_CHECK, check.string()});
  EXPECT_EQ(node.wait(60s), 0) << node.out() << node.err();
}

// Under a Type=notify unit with WatchdogSec=: the daemon says READY=1 with its ready line, then
// WATCHDOG=1 at half the period, and STOPPING=1 on SIGTERM.
TEST_F(RecorderDaemon, TellsSystemdItIsReadyAliveAndStopping) {
  sintonia::testing::NotifySocket systemd((dir_ / "notify").string());
  ::setenv("WATCHDOG_USEC", "400000", 1);
  auto recorder = start_recorder("cyclone");
  ::unsetenv("WATCHDOG_USEC");
  std::string first;
  for (int i = 0; i < 100 && first.empty(); ++i) first = systemd.next();  // up to 20 s
  EXPECT_EQ(first.rfind("READY=1\nSTATUS=sintonia-recorder: recording into", 0), 0u) << first << recorder->err();
  int pings = 0;
  const auto until = std::chrono::steady_clock::now() + 1500ms;
  while (std::chrono::steady_clock::now() < until) pings += systemd.next() == "WATCHDOG=1";
  EXPECT_GE(pings, 5);  // every 200 ms
  EXPECT_LE(pings, 9);
  EXPECT_EQ(recorder->stop(10s), 0) << recorder->err();
  std::string last, m;
  while (!(m = systemd.next()).empty()) last = m;
  EXPECT_EQ(last, "STOPPING=1");
}

TEST_F(RecorderDaemon, RecordsAndServesDatasetsFast) { run("fast", "fast"); }
TEST_F(RecorderDaemon, RecordsAndServesDatasetsCyclone) { run("cyclone", "cyclone"); }
TEST_F(RecorderDaemon, RecordsAndServesDatasetsInteropCycloneToFast) { run("fast", "cyclone"); }

}  // namespace
}  // namespace sintonia::recorder
