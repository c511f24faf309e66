// Writes recordings with the real recorder and POSIX files, and beside them the expected contents
// (from what was published) for tests/mcap/check_mcap.js, npm's @mcap/core reading them back.
//   <dir>/{none,zstd,lz4}/<asset>/<loop>/*.mcap   two loops, rotation by size, a gap, a duplicate
//   <dir>/recovered/quad/roll/recovered.mcap       a torn file (crash mid-chunk) after recover
//   <dir>/dataset/quad/roll/dataset.mcap           an experiment's dataset file
//   <dir>/expected/*.json                          one per loop directory
#include <cstdio>
#include <fstream>
#include <iostream>
#include <set>

#include "expected_json.h"
#include "sintonia/recorder/loop_file.h"
#include "sintonia/recorder/posix_file.h"
#include "sintonia/recorder/recorder.h"
#include "sintonia/recorder/recording_reader.h"
#include "sintonia/recorder/recover.h"
#include "test_streams.h"

using namespace sintonia::recorder;
namespace wire = sintonia::wire;
using sintonia::recorder::testing::ExpectedMessage;
using sintonia::recorder::testing::StreamGenerator;

namespace {

constexpr std::int64_t kT0 = 1'700'000'000'000'000'000LL;

bool write_text(const std::string& path, const std::string& text) {
  std::ofstream o(path);
  o << text;
  return static_cast<bool>(o);
}

int fail(const std::string& why) {
  std::cerr << "recorder_mcap_fixtures: " << why << "\n";
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) return fail("usage: recorder_mcap_fixtures DIR");
  const std::string root = argv[1];
  PosixFileSystem fs;
  if (!fs.make_directories(root + "/expected").ok) return fail("cannot create " + root);

  const StreamGenerator roll("quad", "roll", 11, 10, 0.001);
  const StreamGenerator vout("ups", "vout", 12, 7, 0.0002);
  const GainCommitEvent gain{"quad", "roll", 7, "9f86d081", {0.5, -1.25, 2e-3}, 1050, roll.stamp_ns(50)};
  const wire::ExperimentEvent started{"quad", "roll", "exp-9", wire::ExperimentPhase::EXPERIMENT_STARTED, 2000, roll.stamp_ns(1000), ""};
  const wire::ExperimentEvent finished{"quad", "roll", "exp-9", wire::ExperimentPhase::EXPERIMENT_FINISHED, 2499, roll.stamp_ns(1499), "done"};

  for (const auto comp : {mcap::Compression::kNone, mcap::Compression::kZstd, mcap::Compression::kLz4}) {
    const std::string name = comp == mcap::Compression::kNone ? "none" : mcap::compression_name(comp);
    RecorderConfig cfg;
    cfg.output_dir = root + "/" + name;
    cfg.writer.compression = comp;
    cfg.writer.chunk_size_bytes = 16 * 1024;
    cfg.rotate_bytes = 64 * 1024;
    std::vector<ExpectedMessage> exp_roll, exp_vout;
    {
      Recorder rec(cfg, fs);
      for (std::uint64_t b = 0; b < 300; ++b) {
        const std::int64_t now = kT0 + static_cast<std::int64_t>(b) * 1'000'000;
        if (b == 5) rec.ingest(gain, now);
        if (b == 100) rec.ingest(started, now);
        if (b != 30) {
          if (rec.ingest(roll.batch(b), now).result != IngestResult::kRecorded) return fail("roll ingest");
          for (const auto& r : roll.rows(b)) exp_roll.push_back(testing::expect_sample("quad", "roll", r));
        }
        if (rec.ingest(vout.batch(b), now).result != IngestResult::kRecorded) return fail("vout ingest");
        for (const auto& r : vout.rows(b)) exp_vout.push_back(testing::expect_sample("ups", "vout", r));
        if (b == 149) rec.ingest(finished, now);
      }
      rec.ingest(roll.batch(50), kT0);  // a repeat: a DUPLICATE, not recorded again
      rec.close();
      for (const auto& s : rec.status()) {
        if (s.failed) return fail(s.error);
      }
    }
    exp_roll.push_back(testing::expect_gain_commit(gain));
    exp_roll.push_back(testing::expect_experiment(started));
    exp_roll.push_back(testing::expect_experiment(finished));
    exp_roll.push_back(testing::expect_gap("quad", "roll", {GapKind::kGap, {300, 10}, 300}, roll.stamp_ns(310)));
    exp_roll.push_back(
        testing::expect_gap("quad", "roll", {GapKind::kDuplicate, {500, 10}, 3000}, roll.stamp_ns(500)));
    if (!write_text(root + "/expected/" + name + "_quad_roll.json",
                    testing::expected_loop_json(name + "/quad/roll", "quad", "roll", 2, exp_roll)) ||
        !write_text(root + "/expected/" + name + "_ups_vout.json",
                    testing::expected_loop_json(name + "/ups/vout", "ups", "vout", 2, exp_vout))) {
      return fail("cannot write expected json");
    }
  }

  // A crash mid-chunk: the file holds the closed chunks and half of the chunk being written.
  {
    MemorySink sink("crash");
    mcap::WriterOptions o;
    o.chunk_size_bytes = 8 * 1024;
    LoopFile f(sink, "quad", "roll", o);
    std::vector<ExpectedMessage> all;  // in write order
    f.write_experiment(started);
    all.push_back(testing::expect_experiment(started));
    std::size_t torn_len = 0;
    std::uint64_t flushed = 0;
    for (std::uint64_t b = 0; b < 100; ++b) {
      for (const auto& r : roll.rows(b)) {
        f.write_sample(r);
        all.push_back(testing::expect_sample("quad", "roll", r));
      }
      if (b == 60) {
        flushed = f.writer().message_count() - f.writer().open_chunk_messages();
        const std::size_t before = sink.bytes().size();
        f.writer().flush_chunk();  // the chunk the "crash" tears in half
        torn_len = before + (sink.bytes().size() - before) / 2;
      }
    }
    const mcap::Bytes torn(sink.bytes().begin(), sink.bytes().begin() + static_cast<long>(torn_len));
    if (!fs.make_directories(root + "/recovered/quad/roll").ok) return fail("mkdir recovered");
    IoStatus st;
    auto out = PosixFileSink::create(root + "/recovered/quad/roll/recovered.mcap", st);
    if (!out) return fail(st.error);
    const auto rep = mcap::recover_mcap(torn, *out);
    if (!rep.output.ok) return fail(rep.output.error);
    if (rep.messages != flushed) {
      return fail("recover kept " + std::to_string(rep.messages) + " messages, expected " + std::to_string(flushed));
    }
    all.resize(flushed);
    if (!write_text(root + "/expected/recovered_quad_roll.json",
                    testing::expected_loop_json("recovered/quad/roll", "quad", "roll", 1, all))) {
      return fail("cannot write expected json");
    }
  }

  // A dataset file for experiment exp-9 (from the zstd recording).
  {
    // Rebuild the loop from the published data instead of globbing: the same rows the file holds.
    LoopRecording lr;
    lr.asset_id = "quad";
    lr.loop_id = "roll";
    for (std::uint64_t b = 0; b < 300; ++b) {
      if (b == 30) continue;
      for (const auto& r : roll.rows(b)) lr.samples.push_back(r);
    }
    lr.experiments = {started, finished};
    lr.gain_commits = {gain};
    const Dataset d = extract_dataset({{"quad/roll", lr}}, {"quad", "roll", "exp-9", 0, 0});
    if (!fs.make_directories(root + "/dataset/quad/roll").ok) return fail("mkdir dataset");
    IoStatus st;
    auto out = PosixFileSink::create(root + "/dataset/quad/roll/dataset.mcap", st);
    if (!out) return fail(st.error);
    if (!write_dataset_mcap(d, *out).ok) return fail("dataset write");
    std::vector<ExpectedMessage> exp;
    exp.push_back(testing::expect_gain_commit(gain));
    exp.push_back(testing::expect_experiment(started));
    exp.push_back(testing::expect_experiment(finished));
    for (std::uint64_t b = 100; b < 150; ++b) {
      for (const auto& r : roll.rows(b)) exp.push_back(testing::expect_sample("quad", "roll", r));
    }
    if (!write_text(root + "/expected/dataset_quad_roll.json",
                    testing::expected_loop_json("dataset/quad/roll", "quad", "roll", 1, exp))) {
      return fail("cannot write expected json");
    }
  }
  std::cout << "fixtures written to " << root << "\n";
  return 0;
}
