#include "sintonia/recorder/recorder.h"

#include <gtest/gtest.h>

#include "json_out.h"
#include "sintonia/recorder/loop_file.h"
#include "sintonia/recorder/mcap_reader.h"
#include "sintonia/recorder/recording_reader.h"
#include "sintonia/recorder/recover.h"
#include "sintonia/recorder/render.h"
#include "test_streams.h"

namespace sintonia::recorder {
namespace {

using testing::MemoryFileSystem;
using testing::StreamGenerator;

constexpr std::int64_t kT0 = 1'700'000'000'000'000'000LL;

RecorderConfig config() {
  RecorderConfig c;
  c.output_dir = "/rec";
  c.writer.chunk_size_bytes = 8 * 1024;
  return c;
}

std::vector<mcap::ByteView> files_of(const MemoryFileSystem& fs, const std::string& prefix = "") {
  std::vector<mcap::ByteView> out;
  for (const auto& p : fs.order) {
    if (p.rfind(prefix, 0) == 0) out.emplace_back(fs.files.at(p)->bytes());
  }
  return out;
}

std::vector<SampleRow> expected_rows(const StreamGenerator& g, std::uint64_t batches,
                                     const std::set<std::uint64_t>& skip = {}) {
  std::vector<SampleRow> out;
  for (std::uint64_t b = 0; b < batches; ++b) {
    if (skip.count(b) != 0) continue;
    const auto r = g.rows(b);
    out.insert(out.end(), r.begin(), r.end());
  }
  return out;
}

TEST(Recorder, HoldsWhatTheLoopsPublishedSampleForSample) {
  MemoryFileSystem fs;
  Recorder rec(config(), fs);
  const StreamGenerator a("quad", "roll", 1), b("quad", "pitch", 2), c("ups", "vout", 3, 7, 0.0002);
  const wire::ExperimentEvent start{"quad", "roll", "exp-1", wire::ExperimentPhase::EXPERIMENT_STARTED, 1200, kT0 + 200'000'000, ""};
  const GainCommitEvent gain{"quad", "roll", 4, "abc123", {1.5, -0.25, 3e-7}, 1100, kT0 + 100'000'000};
  for (std::uint64_t i = 0; i < 300; ++i) {
    ASSERT_EQ(rec.ingest(a.batch(i), kT0).result, IngestResult::kRecorded);
    ASSERT_EQ(rec.ingest(b.batch(i), kT0).result, IngestResult::kRecorded);
    ASSERT_EQ(rec.ingest(c.batch(i), kT0).result, IngestResult::kRecorded);
    if (i == 10) {
      ASSERT_EQ(rec.ingest(gain, kT0).result, IngestResult::kRecorded);
    }
    if (i == 20) {
      ASSERT_EQ(rec.ingest(start, kT0).result, IngestResult::kRecorded);
    }
  }
  rec.close();
  ASSERT_EQ(fs.order.size(), 3U);  // one file per loop
  for (const auto& p : fs.order) {
    mcap::RecordVisitor v;
    const auto r = mcap::scan_mcap(fs.files.at(p)->bytes(), v);
    EXPECT_TRUE(r.complete) << p << ": " << r.problem;
  }
  const auto loops = load_loops(files_of(fs));
  ASSERT_EQ(loops.size(), 3U);
  EXPECT_EQ(loops.at("quad/roll").samples, expected_rows(a, 300));
  EXPECT_EQ(loops.at("quad/pitch").samples, expected_rows(b, 300));
  EXPECT_EQ(loops.at("ups/vout").samples, expected_rows(c, 300));
  ASSERT_EQ(loops.at("quad/roll").gain_commits.size(), 1U);
  EXPECT_EQ(loops.at("quad/roll").gain_commits[0].values, gain.values);
  EXPECT_EQ(loops.at("quad/roll").gain_commits[0].hash, "abc123");
  ASSERT_EQ(loops.at("quad/roll").experiments.size(), 1U);
  EXPECT_EQ(loops.at("quad/roll").experiments[0].step, 1200);
  for (const auto& s : rec.status()) {
    EXPECT_EQ(s.samples_missing, 0U) << s.loop;
    EXPECT_FALSE(s.failed);
  }
  EXPECT_EQ(fs.order[0].rfind("/rec/quad/roll/", 0), 0U) << fs.order[0];
}

TEST(Recorder, RecordsGapsInsideTheFileAndInfoShowsThem) {
  MemoryFileSystem fs;
  Recorder rec(config(), fs);
  const StreamGenerator a("quad", "roll", 1);
  for (std::uint64_t i = 0; i < 100; ++i) {
    if (i == 30 || i == 31 || i == 70) continue;  // lost in transport: seqs 300..319 and 700..709
    rec.ingest(a.batch(i), kT0);
  }
  rec.ingest(a.batch(50), kT0);  // a repeat: seqs 500..509
  rec.close();
  const auto info = inspect_file(fs.files.at(fs.order[0])->bytes());
  ASSERT_TRUE(info.scan.complete) << info.scan.problem;
  EXPECT_EQ(info.index_problem, "");
  ASSERT_EQ(info.gaps.size(), 3U);
  EXPECT_EQ(info.gaps[0].anomaly, (SeqAnomaly{GapKind::kGap, {300, 20}, 300}));
  EXPECT_EQ(info.gaps[1].anomaly, (SeqAnomaly{GapKind::kGap, {700, 10}, 700}));
  EXPECT_EQ(info.gaps[2].anomaly, (SeqAnomaly{GapKind::kDuplicate, {500, 10}, 1000}));
  EXPECT_EQ(info.gaps[0].detected_stamp_ns, a.stamp_ns(320));
  ASSERT_EQ(info.streams.size(), 1U);
  EXPECT_EQ(info.streams[0].samples, 970U);
  EXPECT_EQ(info.streams[0].gap_events, 2U);
  EXPECT_EQ(info.streams[0].net_missing(), 30U);
  EXPECT_TRUE(info.has_gaps());
  const auto text = info_text("f.mcap", info);
  EXPECT_NE(text.find("2 gap(s), 30 samples skipped"), std::string::npos) << text;
  EXPECT_EQ(sintonia::testing::at(sintonia::testing::document(info_json("f.mcap", info)), "net_missing"), 30);
  const auto s = rec.status().at(0);
  EXPECT_EQ(s.samples_expected, 1000U);
  EXPECT_EQ(s.samples_recorded, 970U);
  EXPECT_EQ(s.samples_missing, 30U);
  EXPECT_EQ(s.duplicates, 10U);
  // The close-time summary metadata agrees.
  bool found = false;
  for (const auto& m : info.metadata) {
    if (m.name != "sintonia.streams") continue;
    found = true;
    EXPECT_EQ(m.metadata.at("stream.missing"), "30");
    EXPECT_EQ(m.metadata.at("file.samples"), "970");
  }
  EXPECT_TRUE(found);
}

TEST(Recorder, KeepsRecordingAcrossAPublisherRestart) {
  MemoryFileSystem fs;
  Recorder rec(config(), fs);
  const StreamGenerator first("quad", "roll", 1);
  const StreamGenerator second("quad", "roll", 2, 10, 0.001, kT0 + 3'600'000'000'000LL);  // an hour later
  for (std::uint64_t i = 0; i < 50; ++i) rec.ingest(first.batch(i), kT0);
  for (std::uint64_t i = 0; i < 30; ++i) {
    ASSERT_EQ(rec.ingest(second.batch(i), kT0).result, IngestResult::kRecorded);
  }
  rec.close();
  const auto info = inspect_file(fs.files.at(fs.order[0])->bytes());
  ASSERT_EQ(info.gaps.size(), 1U);
  EXPECT_EQ(info.gaps[0].anomaly, (SeqAnomaly{GapKind::kRestart, {0, 10}, 500}));
  EXPECT_EQ(info.streams.at(0).restarts, 1U);
  auto expect = expected_rows(first, 50);
  const auto more = expected_rows(second, 30);
  expect.insert(expect.end(), more.begin(), more.end());
  EXPECT_EQ(load_loops(files_of(fs)).at("quad/roll").samples, expect);
  EXPECT_EQ(rec.status().at(0).samples_expected, 800U);
  EXPECT_EQ(rec.status().at(0).samples_missing, 0U);
  // A dataset over both runs has no false gaps.
  const auto d = extract_dataset(load_loops(files_of(fs)), {"quad", "roll", "", kT0, kT0 + 4'000'000'000'000LL});
  EXPECT_TRUE(d.loss.complete());
  EXPECT_EQ(d.loss.received, 800U);
}

TEST(Recorder, RotatesBySizeWithoutLosingOrInventingSamples) {
  MemoryFileSystem fs;
  auto cfg = config();
  cfg.rotate_bytes = 64 * 1024;
  Recorder rec(cfg, fs);
  const StreamGenerator a("quad", "roll", 5);
  for (std::uint64_t i = 0; i < 1000; ++i) rec.ingest(a.batch(i), kT0 + static_cast<std::int64_t>(i));
  rec.close();
  ASSERT_GE(fs.order.size(), 3U);
  for (const auto& p : fs.order) {
    const auto info = inspect_file(fs.files.at(p)->bytes());
    EXPECT_TRUE(info.scan.complete) << p;
    EXPECT_FALSE(info.has_gaps()) << p;
    EXPECT_LE(fs.files.at(p)->bytes().size(), 64U * 1024 + 16 * 1024) << p;  // limit + one chunk + summary
  }
  EXPECT_EQ(load_loops(files_of(fs)).at("quad/roll").samples, expected_rows(a, 1000));
}

TEST(Recorder, RotatesByTimeOnTick) {
  MemoryFileSystem fs;
  auto cfg = config();
  cfg.rotate_period_ns = 10'000'000'000LL;
  Recorder rec(cfg, fs);
  const StreamGenerator a("quad", "roll", 5);
  for (std::uint64_t i = 0; i < 100; ++i) {
    const std::int64_t now = kT0 + static_cast<std::int64_t>(i) * 1'000'000'000LL;  // 1 s per batch
    rec.ingest(a.batch(i), now);
    rec.tick(now);
  }
  rec.close();
  EXPECT_EQ(fs.order.size(), 10U);  // rotations at 10, 20, ..., 90 s
  EXPECT_EQ(load_loops(files_of(fs)).at("quad/roll").samples, expected_rows(a, 100));
}

TEST(Recorder, TickFlushesAChunkOpenLongerThanTheFlushPeriod) {
  MemoryFileSystem fs;
  Recorder rec(config(), fs);
  const StreamGenerator a("quad", "roll", 5);
  rec.ingest(a.batch(0), kT0);
  const auto* sink = fs.files.at(fs.order[0]);
  const auto synced_before = sink->syncs();
  rec.tick(kT0 + 999'999'999);
  EXPECT_EQ(sink->syncs(), synced_before);
  rec.tick(kT0 + 1'000'000'000);
  EXPECT_EQ(sink->syncs(), synced_before + 1);
  // What is durable now holds the batch.
  const mcap::Bytes durable(sink->bytes().begin(), sink->bytes().begin() + static_cast<long>(sink->synced_size()));
  EXPECT_EQ(load_loops({durable}).at("quad/roll").samples, a.rows(0));
}

TEST(Recorder, IgnoresUnselectedLoopsAndReportsSelectedLoopsNeverSeen) {
  MemoryFileSystem fs;
  auto cfg = config();
  cfg.loops = {"quad/roll", "quad/ghost"};
  Recorder rec(cfg, fs);
  const StreamGenerator a("quad", "roll", 1), b("quad", "yaw", 2);
  EXPECT_EQ(rec.ingest(a.batch(0), kT0).result, IngestResult::kRecorded);
  const auto st = rec.ingest(b.batch(0), kT0);
  EXPECT_EQ(st.result, IngestResult::kIgnored);
  EXPECT_EQ(st.error, "loop quad/yaw is not selected for recording");
  EXPECT_EQ(rec.selected_but_unseen(), (std::vector<std::string>{"quad/ghost"}));
  rec.close();
  EXPECT_EQ(fs.order.size(), 1U);
}

TEST(Recorder, RejectsMalformedInputWithAClearErrorAndKeepsRecordingOthers) {
  MemoryFileSystem fs;
  Recorder rec(config(), fs);
  const StreamGenerator a("quad", "roll", 1);
  auto bad = a.batch(0);
  bad.loop_id = "../etc";
  auto st = rec.ingest(bad, kT0);
  EXPECT_EQ(st.result, IngestResult::kRejected);
  EXPECT_EQ(st.error, "loop_id must match [A-Za-z0-9_.-]{1,64} (got \"../etc\")");
  bad = a.batch(0);
  bad.control.pop_back();
  st = rec.ingest(bad, kT0);
  EXPECT_EQ(st.result, IngestResult::kRejected);
  EXPECT_NE(st.error.find("equal length"), std::string::npos) << st.error;
  bad = a.batch(0);
  bad.ts_s = 0;
  EXPECT_EQ(rec.ingest(bad, kT0).error, "quad/roll: ts_s must be finite and > 0 (got 0)");
  // A phase outside the enum (a rogue writer's) is refused, not recorded as some other marker.
  const wire::ExperimentEvent rogue{"quad", "roll", "exp-1", static_cast<wire::ExperimentPhase>(7), 1, kT0, ""};
  st = rec.ingest(rogue, kT0);
  EXPECT_EQ(st.result, IngestResult::kRejected);
  EXPECT_EQ(st.error, "phase must be EXPERIMENT_STARTED, EXPERIMENT_FINISHED or EXPERIMENT_ABORTED (got 7)");
  for (std::uint64_t i = 0; i < 50; ++i) EXPECT_EQ(rec.ingest(a.batch(i), kT0).result, IngestResult::kRecorded);
  rec.close();
  EXPECT_EQ(load_loops(files_of(fs)).at("quad/roll").samples, expected_rows(a, 50));
}

TEST(Recorder, AnUnwritableDirectoryStopsOnlyThatLoop) {
  MemoryFileSystem fs;
  fs.unwritable = {"/rec/quad/roll"};
  Recorder rec(config(), fs);
  const StreamGenerator a("quad", "roll", 1), b("quad", "pitch", 2);
  for (std::uint64_t i = 0; i < 100; ++i) {
    const auto sa = rec.ingest(a.batch(i), kT0);
    EXPECT_EQ(sa.result, IngestResult::kFailed);
    EXPECT_EQ(sa.error, "recording of quad/roll stopped: mkdir /rec/quad/roll: Permission denied");
    EXPECT_EQ(rec.ingest(b.batch(i), kT0).result, IngestResult::kRecorded);
  }
  rec.close();
  EXPECT_EQ(load_loops(files_of(fs)).at("quad/pitch").samples, expected_rows(b, 100));
  for (const auto& s : rec.status()) {
    if (s.loop == "quad/roll") {
      EXPECT_TRUE(s.failed);
      EXPECT_EQ(s.samples_lost_io, 1000U);
    } else {
      EXPECT_FALSE(s.failed);
    }
  }
}

TEST(Recorder, ADiskFullStopsOnlyThatLoopAndItsFileKeepsItsClosedChunks) {
  MemoryFileSystem fs;
  fs.capacity["/rec/quad/roll"] = 40 * 1024;
  Recorder rec(config(), fs);
  const StreamGenerator a("quad", "roll", 1), b("quad", "pitch", 2);
  IngestStatus first_failure;
  std::uint64_t failed_at = 0;
  for (std::uint64_t i = 0; i < 400; ++i) {
    const auto sa = rec.ingest(a.batch(i), kT0);
    if (sa.result == IngestResult::kFailed && first_failure.error.empty()) {
      first_failure = sa;
      failed_at = i;
    }
    ASSERT_EQ(rec.ingest(b.batch(i), kT0).result, IngestResult::kRecorded);
  }
  rec.close();
  ASSERT_FALSE(first_failure.error.empty());
  EXPECT_NE(first_failure.error.find("recording of quad/roll stopped: write /rec/quad/roll/"), std::string::npos)
      << first_failure.error;
  EXPECT_NE(first_failure.error.find("No space left on device"), std::string::npos);
  EXPECT_EQ(load_loops(files_of(fs, "/rec/quad/pitch")).at("quad/pitch").samples, expected_rows(b, 400));
  // The full file is unclosed; recovery gives back a prefix of exactly what was published.
  const auto& full = fs.files.at(fs.order[0])->bytes();
  MemorySink out;
  const auto rr = mcap::recover_mcap(full, out);
  ASSERT_TRUE(rr.output.ok);
  const auto rows = load_loops({out.bytes()}).at("quad/roll").samples;
  ASSERT_GT(rows.size(), 0U);
  const auto all = expected_rows(a, failed_at);
  ASSERT_LE(rows.size(), all.size());
  EXPECT_TRUE(std::equal(rows.begin(), rows.end(), all.begin()));
  for (const auto& s : rec.status()) {
    if (s.loop != "quad/roll") continue;
    EXPECT_TRUE(s.failed);
    EXPECT_EQ(rows.size() + s.samples_lost_io, 4000U) << "every sample is either in the file or counted lost";
  }
}

TEST(Recorder, RetriesAFailedLoopAndTheHoleShowsAsAGapInTheNewFile) {
  MemoryFileSystem fs;
  fs.capacity["/rec/quad/roll"] = 16 * 1024;
  auto cfg = config();
  cfg.writer.compression = mcap::Compression::kNone;
  Recorder rec(cfg, fs);
  const StreamGenerator a("quad", "roll", 1);
  std::uint64_t failed_at = 0;
  for (std::uint64_t i = 0; i < 100 && failed_at == 0; ++i) {
    if (rec.ingest(a.batch(i), kT0).result == IngestResult::kFailed) failed_at = i;
  }
  ASSERT_GT(failed_at, 0U);
  fs.capacity.clear();  // the operator freed space
  for (std::uint64_t i = failed_at + 1; i < failed_at + 6; ++i) {
    EXPECT_EQ(rec.ingest(a.batch(i), kT0).result, IngestResult::kFailed);
  }
  rec.tick(kT0 + 4'999'999'999);  // before retry_period_ns: no retry yet
  ASSERT_EQ(fs.order.size(), 1U);
  rec.tick(kT0 + 5'000'000'000);
  ASSERT_EQ(fs.order.size(), 2U);
  for (std::uint64_t i = failed_at + 6; i < failed_at + 20; ++i) {
    EXPECT_EQ(rec.ingest(a.batch(i), kT0 + 5'000'000'000).result, IngestResult::kRecorded);
  }
  rec.close();
  const auto info = inspect_file(fs.files.at(fs.order[1])->bytes());
  ASSERT_TRUE(info.scan.complete);
  ASSERT_EQ(info.gaps.size(), 1U);
  // Batches failed_at + 1 .. failed_at + 5 were never seen by the tracker.
  EXPECT_EQ(info.gaps[0].anomaly, (SeqAnomaly{GapKind::kGap, {(failed_at + 1) * 10, 50}, (failed_at + 1) * 10}));
  EXPECT_EQ(info.streams.at(0).samples, 140U);
}

// A full disk before even the header fits: each retry used to leave a 0-byte .mcap behind, and one
// such file made every later dataset of the loop fail ("missing leading magic").
TEST(Recorder, AFileWhoseHeaderDoesNotFitIsRemovedNotLeftEmpty) {
  MemoryFileSystem fs;
  fs.capacity["/rec/quad/roll"] = 4;
  Recorder rec(config(), fs);
  const StreamGenerator a("quad", "roll", 1);
  const auto st = rec.ingest(a.batch(0), kT0);
  EXPECT_EQ(st.result, IngestResult::kFailed);
  ASSERT_EQ(fs.order.size(), 1U);
  EXPECT_EQ(fs.files.count(fs.order[0]), 0U);  // created, then removed
  rec.tick(kT0 + 5'000'000'000);                // the retry fails the same way
  ASSERT_EQ(fs.order.size(), 2U);
  EXPECT_TRUE(fs.files.empty());
  fs.capacity.clear();
  rec.tick(kT0 + 10'000'000'000);
  EXPECT_EQ(rec.ingest(a.batch(1), kT0 + 10'000'000'000).result, IngestResult::kRecorded);
  ASSERT_EQ(fs.files.size(), 1U);
  rec.close();
  EXPECT_TRUE(inspect_file(fs.files.begin()->second->bytes()).scan.complete);
}

// The same with room for the header and channels but not the first chunk: a file with no data
// is no recording either, and each retry would leave another one.
TEST(Recorder, AFileWhoseFirstChunkDoesNotFitIsRemovedNotLeftHeaderOnly) {
  MemorySink probe;
  { LoopFile header_only(probe, "quad", "roll", config().writer); }
  MemoryFileSystem fs;
  fs.capacity["/rec/quad/roll"] = probe.bytes().size() + 16;
  Recorder rec(config(), fs);
  const StreamGenerator a("quad", "roll", 1);
  IngestStatus st;
  std::uint64_t batches = 0;
  while (st.result == IngestResult::kRecorded && batches < 1000) st = rec.ingest(a.batch(batches++), kT0);
  ASSERT_EQ(st.result, IngestResult::kFailed);
  EXPECT_NE(st.error.find("No space left on device"), std::string::npos) << st.error;
  ASSERT_EQ(fs.order.size(), 1U);
  EXPECT_TRUE(fs.files.empty());  // created, written up to its channels, then removed
  const auto s = rec.status().at(0);
  EXPECT_TRUE(s.files.empty());
  EXPECT_EQ(s.samples_lost_io, batches * 10);  // every sample of the chunk that never landed
  rec.tick(kT0 + 5'000'000'000);              // the retry fails the same way on its first chunk
  for (std::uint64_t i = 0; i < 200; ++i) rec.ingest(a.batch(batches + i), kT0 + 5'000'000'000);
  EXPECT_TRUE(fs.files.empty());
}

// Restarts (kill -9 or not): the new process resumes each loop's accounting from the loop's newest
// file, so the hole between the two processes is a counted gap.
TEST(Recorder, ARestartedRecorderCountsTheHoleSinceTheLastClosedFile) {
  MemoryFileSystem fs;
  const StreamGenerator a("quad", "roll", 1, 5);
  {
    Recorder first(config(), fs);
    for (std::uint64_t b = 0; b < 200; ++b) ASSERT_EQ(first.ingest(a.batch(b), kT0).result, IngestResult::kRecorded);
  }  // closed: its file ends at seq 999
  ASSERT_EQ(fs.order.size(), 1U);
  const std::string first_file = fs.order[0];
  Recorder second(config(), fs);
  for (std::uint64_t b = 331; b < 400; ++b) {  // the first sample after the restart is seq 1655
    ASSERT_EQ(second.ingest(a.batch(b), kT0 + 10'000'000'000).result, IngestResult::kRecorded);
  }
  const auto s = second.status().at(0);
  EXPECT_EQ(s.resumed_from, first_file);
  EXPECT_EQ(s.resumed_next_seq, 1000U);
  EXPECT_EQ(s.samples_missing, 655U);
  EXPECT_EQ(s.gap_events, 1U);
  EXPECT_EQ(s.samples_expected, 1000U);  // 1000 .. 1999
  EXPECT_TRUE(second.take_warnings().empty());
  second.close();
  ASSERT_EQ(fs.order.size(), 2U);
  // In the new file's gap channel and its close-time accounting.
  const auto info = inspect_file(fs.files.at(fs.order[1])->bytes());
  ASSERT_EQ(info.gaps.size(), 1U);
  EXPECT_EQ(info.gaps[0].anomaly, (SeqAnomaly{GapKind::kGap, {1000, 655}, 1000}));
  EXPECT_EQ(info.gaps[0].detected_stamp_ns, a.stamp_ns(1655));
  ASSERT_EQ(info.streams.size(), 1U);
  EXPECT_EQ(info.streams[0].samples, 345U);
  EXPECT_EQ(info.streams[0].net_missing(), 655U);
  std::map<std::string, std::string> streams;
  for (const auto& m : info.metadata) {
    if (m.name == "sintonia.streams") streams = m.metadata;
  }
  EXPECT_EQ(streams.at("stream.first_seq"), "1000");
  EXPECT_EQ(streams.at("stream.missing"), "655");
  EXPECT_EQ(streams.at("file.gap_samples"), "655");
  // And in a dataset spanning both files.
  const auto d = extract_dataset(load_loops(files_of(fs)), DatasetRequest{"quad", "roll", "", a.stamp_ns(900), a.stamp_ns(1700)});
  EXPECT_EQ(d.loss.gaps, (std::vector<SeqRange>{{1000, 655}}));
  EXPECT_EQ(d.loss.missing, 655U);
  EXPECT_EQ(d.loss.received, 100U + 46U);  // 900..999 and 1655..1700
  EXPECT_EQ(d.loss.expected, 801U);
}

TEST(Recorder, ARecorderRestartedAfterAKillRecoversTheTornFileAndCountsWhatItsOpenChunkLost) {
  MemoryFileSystem before;
  const StreamGenerator a("quad", "roll", 1, 5);
  Recorder first(config(), before);
  for (std::uint64_t b = 0; b < 200; ++b) first.ingest(a.batch(b), kT0);
  // kill -9: the file holds what reached it, the open chunk is lost.
  MemoryFileSystem fs;
  const std::string path = before.order.at(0);
  const mcap::Bytes torn = before.files.at(path)->bytes();
  fs.put(path, torn);
  const auto intact = load_loops({torn}).at("quad/roll").samples;
  ASSERT_FALSE(intact.empty());
  const std::uint64_t next = intact.back().seq + 1;
  ASSERT_LT(next, 1000U) << "the open chunk held samples";
  Recorder second(config(), fs);
  for (std::uint64_t b = 331; b < 400; ++b) second.ingest(a.batch(b), kT0 + 10'000'000'000);
  const auto warnings = second.take_warnings();
  ASSERT_EQ(warnings.size(), 1U);
  EXPECT_EQ(warnings[0].rfind("quad/roll: recovered torn " + path + ": kept ", 0), 0U) << warnings[0];
  mcap::RecordVisitor skip;
  EXPECT_TRUE(mcap::scan_mcap(fs.files.at(path)->bytes(), skip).complete) << "recovered in place, closed";
  EXPECT_EQ(load_loops({fs.files.at(path)->bytes()}).at("quad/roll").samples, intact);
  const auto s = second.status().at(0);
  EXPECT_EQ(s.resumed_next_seq, next);
  EXPECT_EQ(s.samples_missing, 1655 - next);
  second.close();
  const auto info = inspect_file(fs.files.at(fs.order.back())->bytes());
  ASSERT_EQ(info.gaps.size(), 1U);
  EXPECT_EQ(info.gaps[0].anomaly, (SeqAnomaly{GapKind::kGap, {next, 1655 - next}, next}));
}

TEST(Recorder, ARestartedRecorderQuarantinesANewestFileThatDoesNotParseAndResumesFromTheOneBefore) {
  MemoryFileSystem fs;
  const StreamGenerator a("quad", "roll", 1, 5);
  {
    Recorder first(config(), fs);
    for (std::uint64_t b = 0; b < 200; ++b) first.ingest(a.batch(b), kT0);
  }
  fs.put("/rec/quad/roll/1800000000000000000_0000.mcap", {});  // 0 bytes, newer by name
  Recorder second(config(), fs);
  second.ingest(a.batch(331), kT0 + 10'000'000'000);
  EXPECT_EQ(second.take_warnings(),
            (std::vector<std::string>{"quad/roll: quarantined /rec/quad/roll/1800000000000000000_0000.mcap as "
                                      "/rec/quad/roll/1800000000000000000_0000.mcap.quarantined: not an MCAP file: "
                                      "missing leading magic"}));
  EXPECT_EQ(fs.files.count("/rec/quad/roll/1800000000000000000_0000.mcap.quarantined"), 1U);
  const auto s = second.status().at(0);
  EXPECT_EQ(s.resumed_next_seq, 1000U);
  EXPECT_EQ(s.samples_missing, 655U);
}

TEST(Recorder, RefusesInputAfterCloseWithoutOpeningFiles) {
  MemoryFileSystem fs;
  Recorder rec(config(), fs);
  rec.close();
  const auto st = rec.ingest(StreamGenerator("quad", "roll", 1).batch(0), kT0);
  EXPECT_EQ(st.result, IngestResult::kFailed);
  EXPECT_EQ(st.error, "recorder is closed");
  EXPECT_TRUE(fs.order.empty());
}

TEST(RecorderConfig, RejectsBadValuesNamingTheField) {
  MemoryFileSystem fs;
  auto c = config();
  c.rotate_bytes = 100;
  EXPECT_THROW(Recorder(c, fs), std::invalid_argument);
  c = config();
  c.loops = {"noslash"};
  try {
    Recorder r(c, fs);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "loops entries must be \"asset_id/loop_id\" (got \"noslash\")");
  }
}

}  // namespace
}  // namespace sintonia::recorder
