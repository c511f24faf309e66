#include <gtest/gtest.h>

#include <sstream>

#include "sintonia/recorder/recorder.h"
#include "sintonia/recorder/recording_reader.h"
#include "test_streams.h"

namespace sintonia::recorder {
namespace {

using testing::MemoryFileSystem;
using testing::StreamGenerator;

constexpr std::int64_t kT0 = 1'700'000'000'000'000'000LL;

// quad/roll: 100 batches of 10 samples (seq 0..999, step 1000..1999, 1 ms apart), batch 30
// (seq 300..309) lost; experiments A [1200, 1399] FINISHED, B [1500, 1549] ABORTED,
// C [1300, 1319] FINISHED (starts in the hole), D started only; gains v2 at step 1100, v3 at 1520.
class DatasetTest : public ::testing::Test {
 protected:
  void SetUp() override {
    RecorderConfig c;
    c.output_dir = "/rec";
    c.rotate_bytes = 64 * 1024;  // several files: datasets span rotations
    Recorder rec(c, fs_);
    auto marker = [&](const char* id, wire::ExperimentPhase p, std::int64_t step) {
      rec.ingest(wire::ExperimentEvent{"quad", "roll", id, p, step, gen_.stamp_ns(static_cast<std::uint64_t>(step - 1000)),
                                 p == wire::ExperimentPhase::EXPERIMENT_ABORTED ? "operator abort" : ""},
                 kT0);
    };
    for (std::uint64_t b = 0; b < 100; ++b) {
      const std::int64_t step = 1000 + static_cast<std::int64_t>(b) * 10;
      if (step == 1100) rec.ingest(GainCommitEvent{"quad", "roll", 2, "h2", {1.0, 2.0}, 1100, gen_.stamp_ns(100)}, kT0);
      if (step == 1200) marker("A", wire::ExperimentPhase::EXPERIMENT_STARTED, 1200);
      if (step == 1300) marker("C", wire::ExperimentPhase::EXPERIMENT_STARTED, 1300);
      if (step == 1500) marker("B", wire::ExperimentPhase::EXPERIMENT_STARTED, 1500);
      if (step == 1520) rec.ingest(GainCommitEvent{"quad", "roll", 3, "h3", {1.5, 2.5}, 1520, gen_.stamp_ns(520)}, kT0);
      if (step == 1600) marker("D", wire::ExperimentPhase::EXPERIMENT_STARTED, 1600);
      if (b != 30) rec.ingest(gen_.batch(b), kT0);
      if (step == 1310) marker("C", wire::ExperimentPhase::EXPERIMENT_FINISHED, 1319);
      if (step == 1390) marker("A", wire::ExperimentPhase::EXPERIMENT_FINISHED, 1399);
      if (step == 1540) marker("B", wire::ExperimentPhase::EXPERIMENT_ABORTED, 1549);
    }
    rec.close();
    std::vector<mcap::ByteView> files;
    for (const auto& p : fs_.order) files.emplace_back(fs_.files.at(p)->bytes());
    ASSERT_GE(files.size(), 2U);
    loops_ = load_loops(files);
  }

  std::vector<SampleRow> rows(std::uint64_t first_seq, std::uint64_t end_seq) const {
    std::vector<SampleRow> out;
    for (std::uint64_t b = 0; b < 100; ++b) {
      for (const auto& r : gen_.rows(b)) {
        if (r.seq >= first_seq && r.seq < end_seq) out.push_back(r);
      }
    }
    return out;
  }

  MemoryFileSystem fs_;
  StreamGenerator gen_{"quad", "roll", 9};
  std::map<std::string, LoopRecording> loops_;
};

TEST_F(DatasetTest, ExperimentWithAGapHasExactLossFiguresAndCanBeRefused) {
  const Dataset d = extract_dataset(loops_, {"quad", "roll", "A", 0, 0});
  EXPECT_EQ(d.outcome, "FINISHED");
  EXPECT_EQ(d.start_step, 1200);
  EXPECT_EQ(d.end_step, 1399);
  EXPECT_EQ(d.loss.expected, 200U);
  EXPECT_EQ(d.loss.received, 190U);
  EXPECT_EQ(d.loss.missing, 10U);
  EXPECT_EQ(d.loss.gaps, (std::vector<SeqRange>{{300, 10}}));
  EXPECT_FALSE(d.loss.complete());
  auto expect = rows(200, 300);
  const auto tail = rows(310, 400);
  expect.insert(expect.end(), tail.begin(), tail.end());
  EXPECT_EQ(d.samples, expect);
  ASSERT_EQ(d.markers.size(), 2U);
  ASSERT_EQ(d.gain_commits.size(), 1U);
  EXPECT_EQ(d.gain_commits[0].version, 2U);  // in force at the start
}

TEST_F(DatasetTest, AbortedExperimentWithoutLossIsComplete) {
  const Dataset d = extract_dataset(loops_, {"quad", "roll", "B", 0, 0});
  EXPECT_EQ(d.outcome, "ABORTED");
  EXPECT_EQ(d.markers[1].reason, "operator abort");
  EXPECT_TRUE(d.loss.complete());
  EXPECT_EQ(d.loss.expected, 50U);
  EXPECT_EQ(d.samples, rows(500, 550));
  ASSERT_EQ(d.gain_commits.size(), 2U);
  EXPECT_EQ(d.gain_commits[0].version, 2U);
  EXPECT_EQ(d.gain_commits[1].version, 3U);
}

TEST_F(DatasetTest, ALossAtTheStartMarkerIsCountedFromTheMarkerSteps) {
  const Dataset d = extract_dataset(loops_, {"quad", "roll", "C", 0, 0});
  EXPECT_EQ(d.loss.expected, 20U);
  EXPECT_EQ(d.loss.received, 10U);
  EXPECT_EQ(d.loss.gaps, (std::vector<SeqRange>{{300, 10}}));
}

TEST_F(DatasetTest, TimeRangeCountsInnerAndEdgeLosses) {
  Dataset d = extract_dataset(loops_, {"quad", "roll", "", gen_.stamp_ns(295), gen_.stamp_ns(314)});
  EXPECT_EQ(d.loss.received, 10U);
  EXPECT_EQ(d.loss.gaps, (std::vector<SeqRange>{{300, 10}}));
  EXPECT_EQ(d.loss.expected, 20U);
  // Starting inside the hole: the neighbour before the range (seq 299) reveals the loss.
  d = extract_dataset(loops_, {"quad", "roll", "", gen_.stamp_ns(302), gen_.stamp_ns(314)});
  EXPECT_EQ(d.loss.received, 5U);
  EXPECT_EQ(d.loss.gaps, (std::vector<SeqRange>{{300, 10}}));  // conservative: the whole hole
  d = extract_dataset(loops_, {"quad", "roll", "", gen_.stamp_ns(400), gen_.stamp_ns(449)});
  EXPECT_TRUE(d.loss.complete());
  EXPECT_EQ(d.samples, rows(400, 450));
}

TEST_F(DatasetTest, BadRequestsGetErrorsThatNameWhatExists) {
  auto message = [&](const DatasetRequest& r) {
    try {
      extract_dataset(loops_, r);
    } catch (const DatasetError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(message({"quad", "yaw", "A", 0, 0}), "unknown loop quad/yaw (recorded loops: quad/roll)");
  EXPECT_EQ(message({"quad", "roll", "Z", 0, 0}),
            "loop quad/roll has no STARTED marker for experiment \"Z\" (experiments: A, C, B, D)");
  EXPECT_EQ(message({"quad", "roll", "D", 0, 0}),
            "experiment \"D\" of loop quad/roll has no FINISHED or ABORTED marker (still running, or the "
            "marker was lost)");
  EXPECT_EQ(message({"quad", "roll", "", 10, 5}), "time range must have from_ns <= to_ns (got 10 > 5)");
}

TEST_F(DatasetTest, CsvHasAHeaderRowAndExactValues) {
  const Dataset d = extract_dataset(loops_, {"quad", "roll", "B", 0, 0});
  std::ostringstream o;
  write_samples_csv("quad", "roll", d.samples, o);
  std::istringstream in(o.str());
  std::string header, first;
  std::getline(in, header);
  std::getline(in, first);
  EXPECT_EQ(header,
            "asset_id,loop_id,seq,step,stamp_ns,ts_s,gain_version,experiment_id,reference,measurement,control,"
            "schedule,switched_off");
  const SampleRow& r = d.samples[0];
  char expect[512];
  std::snprintf(expect, sizeof expect, "quad,roll,500,1500,%lld,0.001,2,,%.17g,%.17g,%.17g,%.17g,%d",
                static_cast<long long>(r.stamp_ns), r.reference, r.measurement, r.control, r.schedule,
                r.switched_off ? 1 : 0);
  EXPECT_EQ(first, expect);
  const std::string before_flag = first.substr(0, first.rfind(','));
  EXPECT_EQ(std::stod(before_flag.substr(before_flag.rfind(',') + 1)), r.schedule);  // exact round trip
  std::size_t lines = 1, off = 0;
  for (std::string l; std::getline(in, l);) {
    ++lines;
    off += l.back() == '1';
  }
  EXPECT_EQ(lines, 50U);
  EXPECT_EQ(off, 10U);  // batch 52 (steps 1520..1529) was recorded switched off
}

TEST_F(DatasetTest, DatasetFileCarriesTheSamplesAndTheLossFigures) {
  const Dataset d = extract_dataset(loops_, {"quad", "roll", "A", 0, 0});
  MemorySink sink;
  ASSERT_TRUE(write_dataset_mcap(d, sink).ok);
  const auto info = inspect_file(sink.bytes());
  ASSERT_TRUE(info.scan.complete);
  bool found = false;
  for (const auto& m : info.metadata) {
    if (m.name != "sintonia.dataset") continue;
    found = true;
    EXPECT_EQ(m.metadata.at("missing"), "10");
    EXPECT_EQ(m.metadata.at("expected"), "200");
    EXPECT_EQ(m.metadata.at("gaps"), "300:10");
    EXPECT_EQ(m.metadata.at("outcome"), "FINISHED");
  }
  EXPECT_TRUE(found);
  EXPECT_EQ(load_loops({sink.bytes()}).at("quad/roll").samples, d.samples);
}

}  // namespace
}  // namespace sintonia::recorder

namespace sintonia::recorder {
namespace {

TEST(AnswerDatasetRequest, ReadsTheFileBeingWrittenAfterAFlushAndReportsLoss) {
  testing::MemoryFileSystem fs;
  RecorderConfig c;
  c.output_dir = "/rec";
  Recorder rec(c, fs);
  const testing::StreamGenerator g("quad", "roll", 3);
  const std::int64_t t0 = 1'700'000'000'000'000'000LL;
  rec.ingest(wire::ExperimentEvent{"quad", "roll", "x", wire::ExperimentPhase::EXPERIMENT_STARTED, 1000, g.stamp_ns(0), ""}, t0);
  for (std::uint64_t b = 0; b < 30; ++b) {
    if (b != 7) rec.ingest(g.batch(b), t0);
  }
  rec.ingest(wire::ExperimentEvent{"quad", "roll", "x", wire::ExperimentPhase::EXPERIMENT_FINISHED, 1299, g.stamp_ns(299), ""}, t0);
  // Still recording: the data is in the open chunk until flushed.
  ASSERT_TRUE(rec.flush("quad", "roll").ok);
  EXPECT_FALSE(rec.flush("quad", "nope").ok);
  MemorySink out("dataset.mcap");
  const auto reply = answer_dataset_request({fs.files.at(fs.order[0])->bytes()}, {"quad", "roll", "x", 0, 0}, out);
  ASSERT_TRUE(reply.ok) << reply.error;
  EXPECT_EQ(reply.outcome, "FINISHED");
  EXPECT_EQ(reply.loss.expected, 300U);
  EXPECT_EQ(reply.loss.missing, 10U);
  EXPECT_EQ(reply.loss.gaps, (std::vector<SeqRange>{{70, 10}}));
  EXPECT_FALSE(reply.loss.complete());
  EXPECT_EQ(load_loops({out.bytes()}).at("quad/roll").samples.size(), 290U);
  MemorySink out2;
  const auto bad = answer_dataset_request({fs.files.at(fs.order[0])->bytes()}, {"quad", "yaw", "x", 0, 0}, out2);
  EXPECT_FALSE(bad.ok);
  EXPECT_EQ(bad.error, "unknown loop quad/yaw (recorded loops: quad/roll)");
  rec.close();
}

}  // namespace
}  // namespace sintonia::recorder
