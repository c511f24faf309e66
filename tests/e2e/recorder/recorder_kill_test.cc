// kill -9 of the recorder daemon at random moments while a loop's samples flow over real DDS (from
// sample_loop, a process of its own), then a restart, again and again (issue 20). After the last restart and a clean stop:
//   - every file is a closed, valid recording: each restart recovered the file its predecessor
//     was writing (100 % recoverable);
//   - every sample the test published and no file holds is counted, exactly, by the files' own
//     accounting (the /sintonia/gaps channel, as `sintonia record info --json` reports it);
//   - a dataset spanning every kill reports exactly those missing samples: none is accepted across
//     an uncounted gap.
// 5 kills here (label e2e, under a minute); SINTONIA_SOAK=1 runs 100 (label soak).
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <random>
#include <sstream>
#include <thread>

#include "domain.h"
#include "json_out.h"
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
using sintonia::testing::ChildProcess;

constexpr std::int64_t kStart = 1'700'000'000'000'000'000;  // sample_loop's stamps: kStart + seq ms

std::int64_t stamp(std::uint64_t seq) { return kStart + static_cast<std::int64_t>(seq) * 1'000'000; }

int kills() {
  const char* soak = std::getenv("SINTONIA_SOAK");
  return soak != nullptr && std::string(soak) == "1" ? 100 : 5;
}

// The runs of seqs set in `mask`.
std::vector<SeqRange> runs(const std::vector<bool>& mask) {
  std::vector<SeqRange> out;
  for (std::uint64_t s = 0; s < mask.size(); ++s) {
    if (!mask[s]) continue;
    if (!out.empty() && out.back().first_seq + out.back().count == s) ++out.back().count;
    else out.push_back({s, 1});
  }
  return out;
}

class RecorderKill : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("sintonia-recorder-kill-" + std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);  // kept for a look when the test fails
  }
  fs::path loop_dir() const { return dir_ / "rec" / "quad-1" / "rate"; }
  std::size_t files() const {
    std::size_t n = 0;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(loop_dir(), ec)) n += e.path().extension() == ".mcap";
    return n;
  }
  std::unique_ptr<ChildProcess> start_recorder() {
    return std::make_unique<ChildProcess>(std::vector<std::string>{
        SINTONIA_RECORDER_BIN, "--output", (dir_ / "rec").string(), "--vendor", "fast", "--domain",
        std::to_string(lease_.id()), "--partition", partition(), "--sync", "inline", "--chunk-flush-ms", "200",
        "--insecure"});
  }
  // Waits until the recorder just started has opened its file: samples reach it.
  bool wait_for_file(std::size_t count) const {
    for (auto until = std::chrono::steady_clock::now() + 30s; std::chrono::steady_clock::now() < until;) {
      if (files() >= count) return true;
      std::this_thread::sleep_for(10ms);
    }
    return false;
  }
  std::string partition() const { return "reckill-" + std::to_string(getpid()); }

  sintonia::testing::DomainLease lease_;
  fs::path dir_;
};

TEST_F(RecorderKill, EveryLostSampleIsCountedAcrossKill9AndRestart) {
  st::Config c;
  c.backend = st::parse_backend("fast");
  c.domain_id = lease_.id();
  c.partition = partition();
  c.identity = "test";
  c.insecure = true;
  auto t = st::make_transport(c);
  DatasetClient datasets(*t);

  // A 2 kHz loop in a process of its own (sample_loop.cc), publishing whether a recorder is up or not.
  auto recorder = start_recorder();
  ChildProcess loop({SINTONIA_SAMPLE_LOOP, std::to_string(lease_.id()), partition()});
  for (auto until = std::chrono::steady_clock::now() + 30s;
       loop.out().find("PUBLISHING") == std::string::npos && std::chrono::steady_clock::now() < until;) {
    std::this_thread::sleep_for(10ms);
  }
  ASSERT_NE(loop.out().find("PUBLISHING"), std::string::npos) << loop.err() << recorder->err();

  std::mt19937 rng(20);
  std::uniform_int_distribution<int> delay_ms(0, 700);  // before, at and after the 200 ms chunk flushes
  const int n = kills();
  bool ok = wait_for_file(1);
  for (int k = 0; ok && k < n; ++k) {
    std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms(rng)));
    recorder->kill_hard();
    std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms(rng)));  // the loop goes on unrecorded
    recorder = start_recorder();
    ok = wait_for_file(static_cast<std::size_t>(k) + 2);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms(rng)));
  ASSERT_EQ(loop.stop(10s), 0) << loop.err();
  ASSERT_TRUE(ok) << "a restarted recorder opened no file: " << recorder->err();
  const std::string said = loop.out();
  const auto at = said.find("PUBLISHED ");
  ASSERT_NE(at, std::string::npos) << said;
  const std::uint64_t published = std::stoull(said.substr(at + 10));
  std::this_thread::sleep_for(1s);  // the last batches reach the recorder

  // The dataset of the whole run, from the live recorder.
  wire::DatasetRequest req;
  req.req.request_id = "all";
  req.req.requester = "test";
  req.asset_id = "quad-1";
  req.loop_id = "rate";
  req.from_ns = stamp(0);
  req.to_ns = stamp(published - 1);
  ASSERT_TRUE(datasets.wait_for_service(20s));
  std::optional<wire::DatasetReply> all;
  std::string why;
  for (int attempt = 0; attempt < 3 && !all; ++attempt) {
    req.req.request_id = "all-" + std::to_string(attempt);
    if (auto got = datasets.fetch(req, 10s, why)) all = got->reply;
  }
  ASSERT_TRUE(all) << why << recorder->err();
  ASSERT_EQ(all->rep.status, wire::ReplyStatus::STATUS_OK) << all->rep.reason;
  ASSERT_EQ(recorder->stop(10s), 0) << recorder->err();

  // 100 % of the files are closed, valid recordings: one per process, each torn one recovered.
  std::vector<std::string> paths;
  for (const auto& e : fs::directory_iterator(loop_dir())) {
    EXPECT_EQ(e.path().extension(), ".mcap") << e.path() << ": nothing is quarantined or left half-recovered";
    paths.push_back(e.path().string());
  }
  std::sort(paths.begin(), paths.end());
  ASSERT_EQ(paths.size(), static_cast<std::size_t>(n) + 1);
  std::vector<mcap::Bytes> contents(paths.size());
  std::vector<mcap::ByteView> views;
  std::vector<SeqAnomaly> accounting;  // the GAP and LATE records of every file, in file order
  for (std::size_t i = 0; i < paths.size(); ++i) {
    std::string error;
    ASSERT_TRUE(read_file(paths[i], contents[i], error)) << error;
    views.emplace_back(contents[i]);
    const FileInfo info = inspect_file(contents[i]);
    EXPECT_TRUE(info.scan.complete) << paths[i] << ": " << info.scan.problem;
    EXPECT_EQ(info.index_problem, "") << paths[i];
    for (const auto& g : info.gaps) {
      EXPECT_NE(g.anomaly.kind, GapKind::kRestart) << paths[i] << ": the publisher never restarted";
      if (g.anomaly.kind == GapKind::kGap || g.anomaly.kind == GapKind::kLate) accounting.push_back(g.anomaly);
    }
  }

  // What the files hold, against what was published.
  const auto rows = load_loops(views).at("quad-1/rate").samples;
  std::vector<std::uint64_t> held;
  for (const auto& r : rows) held.push_back(r.seq);
  std::sort(held.begin(), held.end());
  ASSERT_EQ(std::adjacent_find(held.begin(), held.end()), held.end()) << "a sample recorded twice";
  EXPECT_EQ(held.front(), 0u);
  EXPECT_EQ(held.back(), published - 1) << "the last batches were lost after the run";
  std::vector<bool> missing(published, true);
  for (const auto s : held) missing[s] = false;
  const std::vector<SeqRange> lost = runs(missing);
  std::uint64_t lost_samples = 0;
  for (const auto& h : lost) lost_samples += h.count;
  EXPECT_GE(lost.size(), 1u) << "the kills lost nothing: the test does not test";
  EXPECT_EQ(held.size() + lost_samples, published);

  // Every lost sample counted in the files' accounting, seq by seq: what the GAP records skipped
  // and no LATE record filled is exactly what no file holds.
  std::vector<bool> counted(published, false);
  for (const auto& a : accounting) {
    for (std::uint64_t s = a.range.first_seq; s < a.range.first_seq + a.range.count; ++s) {
      ASSERT_LT(s, published);
      counted[s] = a.kind == GapKind::kGap;
    }
  }
  EXPECT_EQ(runs(counted), lost);

  // The same figures through `sintonia record info --json` (one line per file).
  ChildProcess info({SINTONIA_RECORD_CLI, "info", "--json", loop_dir().string()});
  ASSERT_TRUE(info.wait(60s).has_value());
  std::istringstream lines(info.out());
  std::uint64_t info_missing = 0;
  std::size_t info_files = 0;
  for (std::string line; std::getline(lines, line);) {
    const auto j = sintonia::testing::document(line);
    EXPECT_EQ(j.at("closed"), true) << line;
    for (const auto& s : j.at("streams")) info_missing += s.at("net_missing").get<std::uint64_t>();
    ++info_files;
  }
  EXPECT_EQ(info_files, paths.size()) << info.err();
  EXPECT_EQ(info_missing, lost_samples);

  // No dataset accepted across an uncounted gap: the one spanning every kill says exactly what is
  // missing.
  EXPECT_EQ(all->expected_samples, published);
  EXPECT_EQ(all->received_samples, held.size());
  EXPECT_EQ(all->missing_samples, lost_samples);
  std::vector<SeqRange> reply_gaps;
  for (const auto& g : all->gaps) reply_gaps.push_back({g.first_seq, g.count});
  EXPECT_EQ(reply_gaps, lost);
}

}  // namespace
}  // namespace sintonia::recorder
