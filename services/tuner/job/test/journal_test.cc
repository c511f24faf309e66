// The journal: framing round trip, torn tails, a writer that resumes after a torn tail, and the
// restart replay of a journal cut at every record boundary (and inside the last record).
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <variant>
#include <vector>

#include <gtest/gtest.h>

#include "sintonia/tuner/journal_file.h"
#include "sintonia/tuner/journal_replay.h"

namespace sintonia::tuner {
namespace {

using wire::JobPhase;

// A guarded-trial job on one loop, as the engine journals it: accepted, experiment, data,
// solving, verifying, committing (stage in flight), commit in flight, committed (version 2),
// guarded trial (experiment in flight), done.
std::vector<JournalRecord> job_records() {
  std::vector<JournalRecord> v;
  auto rec = [&](JobPhase p, const std::string& exp, std::uint64_t committed, bool in_flight, bool fin) {
    JournalRecord r;
    r.seq = v.size() + 1;
    r.job_id = "j1";
    r.requester = "op";
    r.request_id = "op-7";
    r.asset_id = "a";
    r.recipe = "generic";
    r.loop_ids = {"L1"};
    r.policy = wire::ApplyPolicy::APPLY_GUARDED_TRIAL;
    r.phase = p;
    r.loops = {{"L1", 1, committed, in_flight}};
    r.experiment_in_flight = exp;
    r.experiment_loop_id = exp.empty() ? "" : "L1";
    r.final = fin;
    r.reason = fin ? "" : "transition";
    v.push_back(r);
  };
  rec(JobPhase::PHASE_QUEUED, "", 0, false, false);
  rec(JobPhase::PHASE_EXPERIMENT, "j1-s0-1", 0, false, false);
  rec(JobPhase::PHASE_DATA, "", 0, false, false);
  rec(JobPhase::PHASE_SOLVING, "", 0, false, false);
  rec(JobPhase::PHASE_VERIFYING, "", 0, false, false);
  rec(JobPhase::PHASE_COMMITTING, "", 0, true, false);
  rec(JobPhase::PHASE_COMMITTING, "", 0, true, false);
  rec(JobPhase::PHASE_COMMITTING, "", 2, false, false);
  rec(JobPhase::PHASE_GUARDED_TRIAL, "j1-s0-guard-2", 2, false, false);
  rec(JobPhase::PHASE_DONE, "", 2, false, true);
  return v;
}

std::string encode_all(const std::vector<JournalRecord>& v) {
  std::string s;
  for (const auto& r : v) s += encode_journal_record(r);
  return s;
}

TEST(JournalFraming, RoundTripsEveryField) {
  const auto v = job_records();
  const auto c = parse_journal(encode_all(v));
  EXPECT_FALSE(c.torn_tail);
  ASSERT_EQ(c.records.size(), v.size());
  for (std::size_t i = 0; i < v.size(); ++i) EXPECT_EQ(c.records[i], v[i]) << i;
}

TEST(JournalReplay, CutAtEveryRecordBoundaryAndInsideTheNext) {
  const auto v = job_records();
  const std::string all = encode_all(v);
  std::vector<std::size_t> boundaries{0};
  for (const auto& r : v) boundaries.push_back(boundaries.back() + encode_journal_record(r).size());
  for (std::size_t n = 0; n <= v.size(); ++n) {
    // At the boundary after n records, and torn halfway into record n+1.
    std::vector<std::size_t> cuts{boundaries[n]};
    if (n < v.size()) cuts.push_back(boundaries[n] + (boundaries[n + 1] - boundaries[n]) / 2);
    for (const std::size_t cut : cuts) {
      SCOPED_TRACE("records " + std::to_string(n) + ", cut at byte " + std::to_string(cut));
      const auto c = parse_journal(std::string_view(all).substr(0, cut));
      ASSERT_EQ(c.records.size(), n);
      EXPECT_EQ(c.torn_tail, cut != boundaries[n]);
      EXPECT_EQ(c.valid_bytes, boundaries[n]);
      const auto rec = replay_journal(c.records, 100);
      if (n == 0 || n == v.size()) {  // nothing started, or the job finished
        EXPECT_TRUE(rec.empty());
        continue;
      }
      ASSERT_EQ(rec.size(), 1u);
      const Recovery& r = rec[0];
      const JournalRecord& last = v[n - 1];
      EXPECT_EQ(r.final_phase, JobPhase::PHASE_FAILED);
      EXPECT_EQ(r.reason, "tuner restarted during " + phase_name(last.phase));
      std::size_t stops = 0, rollbacks = 0, discards = 0;
      for (const auto& a : r.actions) {
        if (const auto* s = std::get_if<StopExperiment>(&a)) {
          ++stops;
          EXPECT_EQ(s->experiment_id, last.experiment_in_flight);
        }
        if (const auto* g = std::get_if<wire::GainRequest>(&a)) {
          if (g->action == wire::GainAction::GAIN_ROLLBACK) {
            ++rollbacks;
            EXPECT_EQ(g->target_version, 1u);
          }
          if (g->action == wire::GainAction::GAIN_DISCARD) ++discards;
        }
      }
      EXPECT_EQ(stops, last.experiment_in_flight.empty() ? 0u : 1u);
      const bool committed_or_maybe = last.loops[0].committed_version != 0 || last.loops[0].gain_command_in_flight;
      EXPECT_EQ(rollbacks, committed_or_maybe ? 1u : 0u);
      EXPECT_EQ(discards, last.loops[0].gain_command_in_flight ? 1u : 0u);
      // The final record and the result close the job.
      ASSERT_TRUE(std::holds_alternative<WriteJournal>(r.actions[r.actions.size() - 2]));
      const auto& fin = std::get<WriteJournal>(r.actions[r.actions.size() - 2]).record;
      EXPECT_TRUE(fin.final);
      EXPECT_EQ(fin.phase, JobPhase::PHASE_FAILED);
      EXPECT_EQ(fin.seq, 100u);
      ASSERT_TRUE(std::holds_alternative<PublishResult>(r.actions.back()));
      EXPECT_EQ(std::get<PublishResult>(r.actions.back()).result.reason, r.reason);
      // Replaying the journal with the final record appended leaves nothing to recover.
      auto closed = c.records;
      closed.push_back(fin);
      EXPECT_TRUE(replay_journal(closed, 200).empty());
    }
  }
}

TEST(JournalReplay, RecoversOnlyUnfinishedJobsOfInterleavedRecords) {
  auto a = job_records();
  auto b = job_records();
  for (auto& r : b) r.job_id = "j2";
  std::vector<JournalRecord> mixed{a[0], b[0], a[1], b[1], b[2], a[2], a[3], a[9]};  // j1 finished, j2 in DATA
  const auto rec = replay_journal(mixed, 50);
  ASSERT_EQ(rec.size(), 1u);
  EXPECT_EQ(rec[0].job_id, "j2");
  EXPECT_EQ(rec[0].reason, "tuner restarted during PHASE_DATA");
}

TEST(JournalWriter, AppendsDurablyAndTruncatesATornTail) {
  const auto dir = std::filesystem::temp_directory_path() / ("sintonia_journal_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "jobs.journal").string();
  std::filesystem::remove(path);
  const auto v = job_records();
  {
    JournalWriter w(path);
    EXPECT_TRUE(w.existing().records.empty());
    for (std::size_t i = 0; i < 5; ++i) w.append(v[i]);
  }
  // A crash mid-write: half of record 6 reaches the disk.
  {
    const std::string half = encode_journal_record(v[5]).substr(0, 7);
    std::ofstream f(path, std::ios::binary | std::ios::app);
    f << half;
  }
  EXPECT_TRUE(read_journal(path).torn_tail);
  {
    JournalWriter w(path);
    EXPECT_EQ(w.existing().records.size(), 5u);
    EXPECT_TRUE(w.existing().torn_tail);
    w.append(v[5]);
  }
  const auto c = read_journal(path);
  EXPECT_FALSE(c.torn_tail);
  ASSERT_EQ(c.records.size(), 6u);
  EXPECT_EQ(c.records[5], v[5]);
  EXPECT_TRUE(read_journal((dir / "missing").string()).records.empty());
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace sintonia::tuner
