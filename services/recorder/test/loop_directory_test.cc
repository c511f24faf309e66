#include "sintonia/recorder/loop_directory.h"

#include <gtest/gtest.h>

#include "sintonia/recorder/dataset_export.h"
#include "test_streams.h"

namespace sintonia::recorder {
namespace {

using testing::MemoryFileSystem;
using testing::StreamGenerator;

constexpr std::int64_t kT0 = 1'700'000'000'000'000'000LL;
const std::string kDir = "/rec/quad/roll";

// Two closed recordings of quad/roll (seqs 0..499, 500..999), as a recorder leaves them.
void record_two_files(MemoryFileSystem& fs, const StreamGenerator& a) {
  RecorderConfig c;
  c.output_dir = "/rec";
  for (std::uint64_t part = 0; part < 2; ++part) {
    Recorder rec(c, fs);
    for (std::uint64_t b = 50 * part; b < 50 * (part + 1); ++b) rec.ingest(a.batch(b), kT0 + static_cast<std::int64_t>(part));
  }
}

TEST(LoopDirectory, FilesThatDoNotParseAreQuarantinedAndTheOthersServeTheDataset) {
  MemoryFileSystem fs;
  const StreamGenerator a("quad", "roll", 1);
  record_two_files(fs, a);
  ASSERT_EQ(fs.order.size(), 2U);
  const std::string good0 = fs.order[0], good1 = fs.order[1];
  fs.put(kDir + "/1500000000000000000_0000.mcap", {});                        // 0 bytes (a full disk)
  mcap::Bytes flipped = fs.files.at(good1)->bytes();
  flipped[0] ^= 0x01;                                                         // one flipped bit
  fs.put(kDir + "/1800000000000000000_0000.mcap", flipped);
  fs.put(kDir + "/notes.txt", {'h', 'i'});                                    // not a recording: ignored

  const LoopFiles lf = read_loop_files(fs, kDir);
  EXPECT_EQ(lf.error, "");
  EXPECT_EQ(lf.paths, (std::vector<std::string>{good0, good1}));
  ASSERT_EQ(lf.quarantined.size(), 2U);
  EXPECT_EQ(lf.quarantined[0].path, kDir + "/1500000000000000000_0000.mcap");
  EXPECT_EQ(lf.quarantined[0].moved_to, kDir + "/1500000000000000000_0000.mcap.quarantined");
  EXPECT_EQ(lf.quarantined[0].reason, "not an MCAP file: missing leading magic");
  EXPECT_EQ(lf.quarantined[0].warning(), "quarantined " + kDir + "/1500000000000000000_0000.mcap as " + kDir +
                                             "/1500000000000000000_0000.mcap.quarantined: not an MCAP file: missing leading magic");
  EXPECT_EQ(lf.quarantined[1].path, kDir + "/1800000000000000000_0000.mcap");
  EXPECT_EQ(lf.quarantined[1].reason, "not an MCAP file: missing leading magic");
  EXPECT_EQ(fs.files.count(kDir + "/1800000000000000000_0000.mcap.quarantined"), 1U);
  EXPECT_EQ(fs.files.count(kDir + "/1800000000000000000_0000.mcap"), 0U);

  // The dataset of the loop is answered from the files that parse, whole.
  MemorySink out;
  const DatasetReply d = answer_dataset_request(
      lf.views(), DatasetRequest{"quad", "roll", "", a.stamp_ns(0), a.stamp_ns(999)}, out);
  ASSERT_TRUE(d.ok) << d.error;
  EXPECT_EQ(d.loss.received, 1000U);
  EXPECT_EQ(d.loss.missing, 0U);

  // Moved aside once: the next read finds nothing to quarantine.
  const LoopFiles again = read_loop_files(fs, kDir);
  EXPECT_EQ(again.paths, lf.paths);
  EXPECT_TRUE(again.quarantined.empty());
}

TEST(LoopDirectory, AMissingDirectoryHasNoFiles) {
  MemoryFileSystem fs;
  const LoopFiles lf = read_loop_files(fs, "/rec/quad/none");
  EXPECT_EQ(lf.error, "");
  EXPECT_TRUE(lf.paths.empty());
  EXPECT_TRUE(lf.quarantined.empty());
}

TEST(LoopDirectory, ReadRecordingDecodesAGoodFileAndNamesWhyABadOneDoesNotParse) {
  MemoryFileSystem fs;
  const StreamGenerator a("quad", "roll", 1);
  record_two_files(fs, a);
  std::map<std::string, LoopRecording> loops;
  EXPECT_EQ(read_recording(fs.files.at(fs.order[0])->bytes(), loops), "");
  EXPECT_EQ(loops.at("quad/roll").samples.size(), 500U);
  EXPECT_EQ(read_recording(mcap::Bytes{}, loops), "not an MCAP file: missing leading magic");
  EXPECT_TRUE(loops.empty());
}

}  // namespace
}  // namespace sintonia::recorder
