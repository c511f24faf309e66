// The recorder on real files: bad conditions (unwritable directory, read-only file system, disk
// full on a small tmpfs and by a size limit) and the sintonia-record commands.
#include <sys/mount.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "json_out.h"
#include "sintonia/recorder/posix_file.h"
#include "sintonia/recorder/recorder.h"
#include "sintonia/recorder/recording_reader.h"
#include "sintonia/recorder/recover.h"
#include "test_streams.h"

namespace sintonia::recorder {
namespace {

namespace fsys = std::filesystem;
using ::sintonia::testing::at;
using ::sintonia::testing::document;
using ::sintonia::testing::Json;
constexpr std::int64_t kT0 = 1'700'000'000'000'000'000LL;

class IoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/sintonia_io_XXXXXX";
    ASSERT_NE(::mkdtemp(tmpl), nullptr);
    dir_ = tmpl;
  }
  void TearDown() override {
    for (const auto& m : mounts_) ::umount2(m.c_str(), MNT_DETACH);
    fsys::remove_all(dir_);
  }
  // Mounts a tmpfs; returns "" or why it could not.
  std::string mount_tmpfs(const std::string& at, const char* options) {
    fsys::create_directories(at);
    if (::mount("tmpfs", at.c_str(), "tmpfs", 0, options) != 0) {
      return std::string("mount tmpfs at ") + at + ": " + std::strerror(errno);
    }
    mounts_.push_back(at);
    return "";
  }
  std::vector<std::string> files_in(const std::string& d) {
    std::vector<std::string> out;
    for (const auto& e : fsys::directory_iterator(d)) out.push_back(e.path());
    std::sort(out.begin(), out.end());
    return out;
  }
  mcap::Bytes read(const std::string& p) {
    mcap::Bytes b;
    std::string err;
    EXPECT_TRUE(read_file(p, b, err)) << err;
    return b;
  }
  std::string dir_;
  std::vector<std::string> mounts_;
};

std::vector<SampleRow> rows(const testing::StreamGenerator& g, std::uint64_t batches) {
  std::vector<SampleRow> out;
  for (std::uint64_t b = 0; b < batches; ++b) {
    const auto r = g.rows(b);
    out.insert(out.end(), r.begin(), r.end());
  }
  return out;
}

TEST_F(IoTest, ALoopWhoseDirectoryCannotBeCreatedFailsClearlyAndOthersRecord) {
  fsys::create_directories(dir_ + "/quad");
  std::ofstream(dir_ + "/quad/roll") << "not a directory";
  RecorderConfig cfg;
  cfg.output_dir = dir_;
  PosixFileSystem pfs;
  const testing::StreamGenerator roll("quad", "roll", 1), pitch("quad", "pitch", 2);
  {
    Recorder rec(cfg, pfs);
    for (std::uint64_t b = 0; b < 50; ++b) {
      const auto st = rec.ingest(roll.batch(b), kT0);
      ASSERT_EQ(st.result, IngestResult::kFailed);
      EXPECT_EQ(st.error, "recording of quad/roll stopped: mkdir " + dir_ + "/quad/roll: Not a directory");
      ASSERT_EQ(rec.ingest(pitch.batch(b), kT0).result, IngestResult::kRecorded);
    }
  }  // destructor closes (the SIGTERM path)
  const auto files = files_in(dir_ + "/quad/pitch");
  ASSERT_EQ(files.size(), 1U);
  EXPECT_EQ(load_loops({read(files[0])}).at("quad/pitch").samples, rows(pitch, 50));
}

TEST_F(IoTest, AReadOnlyFileSystemFailsClearlyAndOthersRecord) {
  const std::string why = mount_tmpfs(dir_ + "/ups", "ro,size=64k");
  if (!why.empty()) GTEST_SKIP() << "needs root to mount a tmpfs: " << why;
  RecorderConfig cfg;
  cfg.output_dir = dir_;
  PosixFileSystem pfs;
  const testing::StreamGenerator vout("ups", "vout", 1), roll("quad", "roll", 2);
  Recorder rec(cfg, pfs);
  const auto st = rec.ingest(vout.batch(0), kT0);
  EXPECT_EQ(st.result, IngestResult::kFailed);
  EXPECT_EQ(st.error, "recording of ups/vout stopped: mkdir " + dir_ + "/ups/vout: Read-only file system");
  for (std::uint64_t b = 0; b < 20; ++b) ASSERT_EQ(rec.ingest(roll.batch(b), kT0).result, IngestResult::kRecorded);
  rec.close();
  EXPECT_EQ(load_loops({read(files_in(dir_ + "/quad/roll").at(0))}).at("quad/roll").samples, rows(roll, 20));
}

// Disk full, for real: the loop's directory is a 64 KiB tmpfs.
TEST_F(IoTest, ADiskFullTmpfsStopsOnlyThatLoopAndItsFileRecovers) {
  const std::string why = mount_tmpfs(dir_ + "/quad/roll", "size=64k");
  if (!why.empty()) GTEST_SKIP() << "needs root to mount a tmpfs: " << why;
  RecorderConfig cfg;
  cfg.output_dir = dir_;
  cfg.writer.compression = mcap::Compression::kNone;
  cfg.writer.chunk_size_bytes = 8 * 1024;
  PosixFileSystem pfs;
  const testing::StreamGenerator roll("quad", "roll", 1), pitch("quad", "pitch", 2);
  std::string error;
  {
    Recorder rec(cfg, pfs);
    for (std::uint64_t b = 0; b < 300; ++b) {
      const auto st = rec.ingest(roll.batch(b), kT0);
      if (st.result == IngestResult::kFailed && error.empty()) error = st.error;
      ASSERT_EQ(rec.ingest(pitch.batch(b), kT0).result, IngestResult::kRecorded);
    }
    rec.close();
    for (const auto& s : rec.status()) {
      if (s.loop == "quad/roll") {
        EXPECT_TRUE(s.failed);
      }
    }
  }
  EXPECT_NE(error.find("recording of quad/roll stopped: write " + dir_ + "/quad/roll/"), std::string::npos) << error;
  EXPECT_NE(error.find("No space left on device"), std::string::npos) << error;
  EXPECT_EQ(load_loops({read(files_in(dir_ + "/quad/pitch").at(0))}).at("quad/pitch").samples, rows(pitch, 300));
  const auto full = read(files_in(dir_ + "/quad/roll").at(0));
  MemorySink out;
  ASSERT_TRUE(mcap::recover_mcap(full, out).output.ok);
  const auto got = load_loops({out.bytes()}).at("quad/roll").samples;
  ASSERT_GT(got.size(), 0U);
  const auto all = rows(roll, 300);
  EXPECT_TRUE(std::equal(got.begin(), got.end(), all.begin()));
}

TEST_F(IoTest, ASizeLimitedFileFailsLikeAFullDisk) {
  IoStatus st;
  auto sink = PosixFileSink::create(dir_ + "/a.mcap", st, 4096);
  ASSERT_TRUE(sink) << st.error;
  const mcap::Bytes block(3000, 1);
  EXPECT_TRUE(sink->write(block).ok);
  const auto w = sink->write(block);
  EXPECT_FALSE(w.ok);
  EXPECT_EQ(w.error, "write " + dir_ + "/a.mcap: No space left on device (size limit 4096 bytes)");
  auto again = PosixFileSink::create(dir_ + "/a.mcap", st);
  EXPECT_FALSE(again);
  EXPECT_EQ(st.error, "create " + dir_ + "/a.mcap: File exists");
}

// ---- sintonia-record ----

struct Run {
  int code;
  std::string out;
  std::string err;
};

Run run(const std::string& args, const std::string& dir) {
  const std::string o = dir + "/stdout.txt", e = dir + "/stderr.txt";
  const std::string cmd = std::string(SINTONIA_RECORD_CLI) + " " + args + " >" + o + " 2>" + e;
  const int rc = std::system(cmd.c_str());
  auto slurp = [](const std::string& p) {
    std::ifstream in(p);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  };
  return {WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, slurp(o), slurp(e)};
}

class CliTest : public IoTest {
 protected:
  void SetUp() override {
    IoTest::SetUp();
    RecorderConfig cfg;
    cfg.output_dir = dir_ + "/rec";
    PosixFileSystem pfs;
    Recorder rec(cfg, pfs);
    for (std::uint64_t b = 0; b < 100; ++b) {
      if (b == 20) rec.ingest(wire::ExperimentEvent{"quad", "roll", "e1", wire::ExperimentPhase::EXPERIMENT_STARTED, 1200, gen_.stamp_ns(200), ""}, kT0);
      if (b != 40) rec.ingest(gen_.batch(b), kT0);
      if (b == 59) rec.ingest(wire::ExperimentEvent{"quad", "roll", "e1", wire::ExperimentPhase::EXPERIMENT_FINISHED, 1599, gen_.stamp_ns(599), ""}, kT0);
    }
    rec.close();
    file_ = files_in(dir_ + "/rec/quad/roll").at(0);
  }
  testing::StreamGenerator gen_{"quad", "roll", 4};
  std::string file_;
};

TEST_F(CliTest, HelpHasExamplesAndExitCodes) {
  const auto r = run("--help", dir_);
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("Examples:"), std::string::npos);
  EXPECT_NE(r.out.find("Exit codes: 0 ok; 1 file problem"), std::string::npos);
  EXPECT_EQ(run("", dir_).code, 2);
  const auto bad = run("frobnicate", dir_);
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("unknown command \"frobnicate\""), std::string::npos);
  EXPECT_EQ(run("info --bogus " + file_, dir_).code, 2);
}

TEST_F(CliTest, InfoShowsStreamsCountsSpanAndGaps) {
  auto r = run("info " + file_, dir_);
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("closed (summary, indexes and CRCs valid)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("/quad/roll/samples  [sintonia.recording.Sample]  990 msgs"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("1 gap(s), 10 samples skipped"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("GAP seq 400 +10"), std::string::npos) << r.out;
  r = run("info --json " + dir_ + "/rec", dir_);  // a directory: searched for .mcap
  EXPECT_EQ(r.code, 0);
  EXPECT_EQ(at(document(r.out), "net_missing"), 10) << r.out;
  EXPECT_EQ(at(document(r.out), "closed"), true);
  EXPECT_EQ(run("info --fail-on-gaps " + file_, dir_).code, 1);
  // Every line of --json is one valid JSON object (checked by node's JSON.parse).
  std::ofstream(dir_ + "/info.json") << r.out;
  const std::string check = std::string("'") + SINTONIA_NODE +
                            "' -e 'const l=require(\"fs\").readFileSync(process.argv[1],\"utf8\").trim().split(\"\\n\");"
                            "for(const x of l){const o=JSON.parse(x);if(o.channels.length!==4)process.exit(3);}' '" +
                            dir_ + "/info.json'";
  EXPECT_EQ(std::system(check.c_str()), 0) << check;
}

TEST_F(CliTest, InfoOnAFileThatIsNotMcapExitsOneWithAClearError) {
  std::ofstream(dir_ + "/junk.mcap") << "hello, world";
  const auto r = run("info " + dir_ + "/junk.mcap", dir_);
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("junk.mcap: not an MCAP file: missing leading magic"), std::string::npos) << r.err;
  const auto m = run("info " + dir_ + "/missing.mcap", dir_);
  EXPECT_EQ(m.code, 1);
  EXPECT_NE(m.err.find("open " + dir_ + "/missing.mcap: No such file or directory"), std::string::npos) << m.err;
}

// A 0-byte file in a loop's directory (left by a full disk) is quarantined by the next recorder
// that records the loop, which goes on from the file before it; info lists it with its reason.
TEST_F(CliTest, AFileTheRecorderQuarantinedIsListedByInfoWithItsReason) {
  const std::string dir = dir_ + "/rec/quad/roll";
  const std::string empty = dir + "/1900000000000000000_0000.mcap";
  std::ofstream{empty};
  RecorderConfig cfg;
  cfg.output_dir = dir_ + "/rec";
  PosixFileSystem pfs;
  Recorder rec(cfg, pfs);
  EXPECT_EQ(rec.ingest(gen_.batch(100), kT0 + 1).result, IngestResult::kRecorded);
  EXPECT_EQ(rec.take_warnings(), (std::vector<std::string>{"quad/roll: quarantined " + empty + " as " + empty +
                                                           ".quarantined: not an MCAP file: missing leading magic"}));
  EXPECT_EQ(rec.status().at(0).resumed_from, file_);
  rec.close();
  auto r = run("info " + dir, dir_);
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find(empty + ".quarantined: quarantined by the recorder (not an MCAP file: missing leading magic)"),
            std::string::npos) << r.out;
  r = run("info --json " + dir, dir_);
  EXPECT_EQ(r.code, 1);
  const auto first = document(r.out.substr(0, r.out.find('\n')));
  EXPECT_EQ(at(first, "file"), empty + ".quarantined");
  EXPECT_EQ(at(first, "quarantined"), true);
  EXPECT_EQ(at(first, "problem"), "not an MCAP file: missing leading magic");
  EXPECT_EQ(files_in(dir), (std::vector<std::string>{file_, rec.status().at(0).files.at(0), empty + ".quarantined"}));
}

TEST_F(CliTest, ExportWritesCsvOfAnExperimentAndRefusesGapsOnRequest) {
  auto r = run("export --loop quad/roll --experiment e1 --out " + dir_ + "/e1.csv " + file_, dir_);
  EXPECT_EQ(r.code, 0) << r.err;
  const Json loss = document(r.err.substr(std::min(r.err.size(), r.err.find("loss: ") + 6)));
  EXPECT_EQ(loss.value("expected", -1), 400) << r.err;
  EXPECT_EQ(loss.value("received", -1), 390) << r.err;
  EXPECT_EQ(loss.value("missing", -1), 10) << r.err;
  std::ifstream csv(dir_ + "/e1.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header, "asset_id,loop_id,seq,step,stamp_ns,ts_s,gain_version,experiment_id,reference,measurement,control,schedule,"
                    "switched_off");
  std::size_t n = 0;
  for (std::string l; std::getline(csv, l);) ++n;
  EXPECT_EQ(n, 390U);
  r = run("export --fail-on-gaps --experiment e1 --out " + dir_ + "/e2.csv " + file_, dir_);
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("10 of 400 samples missing"), std::string::npos) << r.err;
  r = run("export --loop quad/yaw " + file_, dir_);
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("unknown loop quad/yaw (recorded loops: quad/roll)"), std::string::npos) << r.err;
  EXPECT_EQ(run("export --from 5 " + file_, dir_).code, 2);
}

TEST_F(CliTest, RecoverRepairsATornFileThatInfoThenAccepts) {
  const auto bytes = read(file_);
  // Cut inside the last chunk: as if the writer died while writing it.
  mcap::RecordVisitor none;
  const auto scan = mcap::scan_mcap(bytes, none);
  ASSERT_TRUE(scan.complete);
  const auto& last = scan.chunk_indexes.back();
  const std::string torn = dir_ + "/torn.mcap";
  std::ofstream(torn, std::ios::binary)
      .write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(last.chunk_start_offset + last.chunk_length / 2));
  auto r = run("info " + torn, dir_);
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find("NOT CLOSED: torn record at offset"), std::string::npos) << r.out;
  r = run("recover " + torn + " " + dir_ + "/fixed.mcap", dir_);
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("dropped"), std::string::npos);
  r = run("info " + dir_ + "/fixed.mcap", dir_);
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(run("recover " + torn, dir_).code, 2);
  EXPECT_EQ(run("recover " + torn + " " + dir_ + "/fixed.mcap", dir_).code, 1);  // exists: never overwritten
}

TEST_F(CliTest, DatasetWritesAnMcapAndPrintsItsLossFigures) {
  const auto r = run("dataset --loop quad/roll --experiment e1 --out " + dir_ + "/ds.mcap " + file_, dir_);
  EXPECT_EQ(r.code, 0) << r.err;
  const Json loss = document(r.out);
  EXPECT_EQ(loss.value("missing", -1), 10) << r.out;
  EXPECT_EQ(loss.value("duplicates", -1), 0) << r.out;
  EXPECT_EQ(loss.value("complete", true), false) << r.out;
  EXPECT_EQ(loss.value("gaps", Json()), Json::parse(R"([{"first_seq":400,"count":10}])")) << r.out;
  const auto info = inspect_file(read(dir_ + "/ds.mcap"));
  EXPECT_TRUE(info.scan.complete);
  EXPECT_EQ(load_loops({read(dir_ + "/ds.mcap")}).at("quad/roll").samples.size(), 390U);
}

}  // namespace
}  // namespace sintonia::recorder
