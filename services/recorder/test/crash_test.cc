// Crash safety with a real process: a recorder (recorder_crash_writer) is killed with SIGKILL
// while a chunk is open; recover must give back, sample for sample, everything up to at least the
// last chunk it reported durable, and npm's @mcap/core must read the repaired files.
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "expected_json.h"
#include "sintonia/recorder/posix_file.h"
#include "sintonia/recorder/recording_reader.h"
#include "sintonia/recorder/recover.h"
#include "test_streams.h"

namespace sintonia::recorder {
namespace {

namespace fsys = std::filesystem;

struct Child {
  pid_t pid = -1;
  int out = -1;
  ~Child() {
    if (pid > 0) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, nullptr, 0);
    }
    if (out >= 0) ::close(out);
  }
};

// Reads one line from fd within timeout_ms; false on timeout or EOF.
bool read_line(int fd, std::string& buf, std::string& line, int timeout_ms) {
  while (true) {
    const auto nl = buf.find('\n');
    if (nl != std::string::npos) {
      line = buf.substr(0, nl);
      buf.erase(0, nl + 1);
      return true;
    }
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, timeout_ms) <= 0) return false;
    char tmp[4096];
    const ssize_t n = ::read(fd, tmp, sizeof tmp);
    if (n <= 0) return false;
    buf.append(tmp, static_cast<std::size_t>(n));
  }
}

class CrashTest : public ::testing::TestWithParam<const char*> {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/sintonia_crash_XXXXXX";
    ASSERT_NE(::mkdtemp(tmpl), nullptr);
    dir_ = tmpl;
  }
  void TearDown() override { fsys::remove_all(dir_); }
  std::string dir_;
};

TEST_P(CrashTest, Kill9MidChunkLosesAtMostTheOpenChunk) {
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  Child child;
  child.pid = ::fork();
  ASSERT_GE(child.pid, 0);
  if (child.pid == 0) {
    ::dup2(fds[1], 1);
    ::close(fds[0]);
    ::close(fds[1]);
    ::execl(SINTONIA_CRASH_WRITER, SINTONIA_CRASH_WRITER, dir_.c_str(), GetParam(), "3", nullptr);
    ::_exit(127);
  }
  ::close(fds[1]);
  child.out = fds[0];

  std::map<std::string, std::uint64_t> durable;
  std::string buf, line;
  auto take = [&](const std::string& l) {
    std::istringstream in(l);
    std::string word, loop;
    std::uint64_t n = 0;
    if (in >> word >> loop >> n && word == "durable") durable[loop] = n;
  };
  bool ready = false;
  while (!ready && read_line(child.out, buf, line, 30'000)) {
    take(line);
    ready = line == "ready";
  }
  ASSERT_TRUE(ready) << "the writer did not get ready";
  // Let it write on for a moment, then kill it while it is busy.
  const timespec wait{0, 25'000'000};
  ::nanosleep(&wait, nullptr);
  ASSERT_EQ(::kill(child.pid, SIGKILL), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(child.pid, &status, 0), child.pid);
  child.pid = -1;
  ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL);
  while (read_line(child.out, buf, line, 1000)) take(line);
  ASSERT_GE(durable["quad/roll"], 3U * 100U);

  const std::map<std::string, testing::StreamGenerator> gens{
      {"quad/roll", testing::StreamGenerator("quad", "roll", 21, 10, 0.001)},
      {"ups/vout", testing::StreamGenerator("ups", "vout", 22, 7, 0.0002)}};
  const std::string root = dir_ + "/recovered";
  PosixFileSystem pfs;
  ASSERT_TRUE(pfs.make_directories(root + "/expected").ok);
  for (const auto& [key, gen] : gens) {
    const std::string loop_dir = dir_ + "/" + key;
    std::vector<std::string> files;
    for (const auto& e : fsys::directory_iterator(loop_dir)) files.push_back(e.path());
    ASSERT_EQ(files.size(), 1U) << loop_dir;
    mcap::Bytes bytes;
    std::string err;
    ASSERT_TRUE(read_file(files[0], bytes, err)) << err;

    mcap::RecordVisitor none;
    const auto scan = mcap::scan_mcap(bytes, none);
    EXPECT_FALSE(scan.complete) << "a killed writer cannot have closed its file";

    ASSERT_TRUE(pfs.make_directories(root + "/" + key).ok);
    IoStatus st;
    auto sink = PosixFileSink::create(root + "/" + key + "/recovered.mcap", st);
    ASSERT_TRUE(sink) << st.error;
    const auto rep = mcap::recover_mcap(bytes, *sink);
    ASSERT_TRUE(rep.output.ok) << rep.output.error;
    sink.reset();

    mcap::Bytes repaired;
    ASSERT_TRUE(read_file(root + "/" + key + "/recovered.mcap", repaired, err)) << err;
    const auto info = inspect_file(repaired);
    ASSERT_TRUE(info.scan.complete) << info.scan.problem;
    EXPECT_EQ(info.index_problem, "");
    const auto rows = load_loops({repaired}).at(key).samples;

    // Everything reported durable is there, and nothing but what was published, in order.
    EXPECT_GE(rows.size(), durable[key]) << key;
    std::vector<SampleRow> published;
    for (std::uint64_t b = 0; published.size() < rows.size(); ++b) {
      const auto r = gen.rows(b);
      published.insert(published.end(), r.begin(), r.end());
    }
    published.resize(rows.size());
    EXPECT_EQ(rows, published) << key;
    // Whole chunks only: the repaired file has no gap events and its samples end at a chunk edge.
    EXPECT_FALSE(info.has_gaps());

    std::vector<testing::ExpectedMessage> exp;
    for (const auto& r : rows) exp.push_back(testing::expect_sample(gen.asset(), gen.loop(), r));
    std::ofstream(root + "/expected/" + gen.asset() + "_" + gen.loop() + ".json")
        << testing::expected_loop_json(key, gen.asset(), gen.loop(), 1, exp);
    std::cout << key << ": " << durable[key] << " samples reported durable, " << rows.size()
              << " recovered, " << rep.dropped_bytes << " torn bytes dropped\n";
  }
  const std::string cmd = std::string("'") + SINTONIA_NODE + "' '" + SINTONIA_MCAP_CHECK + "' '" + root + "'";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
}

TEST_P(CrashTest, SigtermClosesEveryFileCleanly) {
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  Child child;
  child.pid = ::fork();
  ASSERT_GE(child.pid, 0);
  if (child.pid == 0) {
    ::dup2(fds[1], 1);
    ::close(fds[0]);
    ::close(fds[1]);
    ::execl(SINTONIA_CRASH_WRITER, SINTONIA_CRASH_WRITER, dir_.c_str(), GetParam(), "2", nullptr);
    ::_exit(127);
  }
  ::close(fds[1]);
  child.out = fds[0];
  std::string buf, line;
  bool ready = false;
  while (!ready && read_line(child.out, buf, line, 30'000)) ready = line == "ready";
  ASSERT_TRUE(ready);
  ASSERT_EQ(::kill(child.pid, SIGTERM), 0);
  std::map<std::string, std::uint64_t> closed;
  while (read_line(child.out, buf, line, 10'000)) {
    std::istringstream in(line);
    std::string word, loop;
    std::uint64_t n = 0;
    if (in >> word >> loop >> n && word == "closed") closed[loop] = n;
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child.pid, &status, 0), child.pid);
  child.pid = -1;
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
  ASSERT_EQ(closed.size(), 2U);
  for (const auto& [key, n] : closed) {
    std::vector<std::string> files;
    for (const auto& e : fsys::directory_iterator(dir_ + "/" + key)) files.push_back(e.path());
    ASSERT_EQ(files.size(), 1U);
    mcap::Bytes bytes;
    std::string err;
    ASSERT_TRUE(read_file(files[0], bytes, err)) << err;
    const auto info = inspect_file(bytes);
    EXPECT_TRUE(info.scan.complete) << info.scan.problem;  // no recovery needed
    EXPECT_EQ(info.index_problem, "");
    ASSERT_EQ(info.streams.size(), 1U);
    EXPECT_EQ(info.streams[0].samples, n) << key << ": every sample recorded is in the closed file";
  }
}

INSTANTIATE_TEST_SUITE_P(Compression, CrashTest, ::testing::Values("zstd", "lz4", "none"));

}  // namespace
}  // namespace sintonia::recorder
