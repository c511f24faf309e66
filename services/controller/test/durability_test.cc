// kill -9 durability (issue 4, "Tests: Durability"): a real process commits and persists gain
// versions; it is killed with SIGKILL mid-run; on restart it runs the last committed version and
// the staged, uncommitted set is gone. Label e2e.

#include <fcntl.h>
#include <signal.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace {

// A child process with its stdout on a pipe. Killed and reaped by the destructor if still running.
class Child {
 public:
  explicit Child(const std::vector<std::string>& args) {
    int fds[2];
    if (::pipe(fds) != 0) return;
    pid_ = ::fork();
    if (pid_ == 0) {
      ::dup2(fds[1], STDOUT_FILENO);
      ::close(fds[0]);
      ::close(fds[1]);
      std::vector<char*> argv;
      for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
      argv.push_back(nullptr);
      ::execv(argv[0], argv.data());
      ::_exit(127);
    }
    ::close(fds[1]);
    out_ = ::fdopen(fds[0], "r");
  }
  ~Child() {
    if (pid_ > 0 && !reaped_) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
    if (out_) std::fclose(out_);
  }
  bool started() const { return pid_ > 0 && out_ != nullptr; }
  // Next line of stdout without the newline; false at EOF.
  bool line(std::string& s) {
    char buf[512];
    if (!std::fgets(buf, sizeof buf, out_)) return false;
    s = buf;
    if (!s.empty() && s.back() == '\n') s.pop_back();
    return true;
  }
  int kill9_and_reap() {
    ::kill(pid_, SIGKILL);
    int status = 0;
    ::waitpid(pid_, &status, 0);
    reaped_ = true;
    return status;
  }
  int wait_exit() {
    int status = 0;
    ::waitpid(pid_, &status, 0);
    reaped_ = true;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }

 private:
  pid_t pid_ = -1;
  FILE* out_ = nullptr;
  bool reaped_ = false;
};

struct Report {
  unsigned long long active = 0, used = 0;
  int staged = -1, values_ok = -1;
  unsigned long long versions = 0;
};

Report report(const std::string& dir) {
  Child c({DURABILITY_PROBE, dir, "report"});
  Report r;
  std::string s;
  if (c.started() && c.line(s)) {
    std::sscanf(s.c_str(), "active %llu used %llu staged %d values_ok %d versions %llu", &r.active, &r.used,
                &r.staged, &r.values_ok, &r.versions);
  }
  EXPECT_EQ(c.wait_exit(), 0) << s;
  return r;
}

class Durability : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = (std::filesystem::temp_directory_path() /
            ("sintonia_durability_" + std::to_string(::getpid()) + "_" +
             ::testing::UnitTest::GetInstance()->current_test_info()->name()))
               .string();
    std::filesystem::remove_all(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string dir_;
};

TEST_F(Durability, KillNineWhileIdleKeepsTheLastCommitAndDropsTheStagedSet) {
  {
    Child c({DURABILITY_PROBE, dir_, "run", "50"});
    ASSERT_TRUE(c.started());
    std::string s, last_committed;
    while (c.line(s) && s != "idle") {
      if (s.rfind("committed ", 0) == 0) last_committed = s;
    }
    ASSERT_EQ(s, "idle");
    ASSERT_EQ(last_committed, "committed 51");  // versions 2..51
    const int status = c.kill9_and_reap();
    ASSERT_TRUE(WIFSIGNALED(status));
    EXPECT_EQ(WTERMSIG(status), SIGKILL);
  }
  const Report r = report(dir_);
  EXPECT_EQ(r.active, 51u);
  EXPECT_EQ(r.used, 51u);  // the restarted loop runs the last committed version
  EXPECT_EQ(r.staged, 0);  // the staged version 52 is gone
  EXPECT_EQ(r.values_ok, 1);
  EXPECT_EQ(r.versions, 51u);
}

TEST_F(Durability, KillNineDuringCommitsNeverLosesOrTearsACommit) {
  // Kill at several points of a busy run; each restart resumes from the file of the previous.
  unsigned long long expected_floor = 1;
  for (int round = 0; round < 5; ++round) {
    unsigned long long last_seen = 0;
    {
      Child c({DURABILITY_PROBE, dir_, "run", "1000000"});
      ASSERT_TRUE(c.started());
      std::string s;
      int commits_seen = 0;
      const int kill_after = 40 + 37 * round;  // fixed, different kill points
      while (commits_seen < kill_after && c.line(s)) {
        unsigned long long v = 0;
        if (std::sscanf(s.c_str(), "committed %llu", &v) == 1) {
          last_seen = v;
          ++commits_seen;
        }
      }
      ASSERT_EQ(commits_seen, kill_after);
      const int status = c.kill9_and_reap();
      ASSERT_TRUE(WIFSIGNALED(status));
    }
    const Report r = report(dir_);
    // Printed only after the save returned, so the file holds at least last_seen; the process
    // may have saved one or more further commits before the signal landed.
    EXPECT_GE(r.active, last_seen) << "round " << round;
    EXPECT_GE(r.active, expected_floor);
    EXPECT_EQ(r.used, r.active);
    EXPECT_EQ(r.staged, 0);
    EXPECT_EQ(r.values_ok, 1);
    EXPECT_EQ(r.versions, r.active);
    expected_floor = r.active;
    // The restart removed any temporary file the killed writer left: only the loop file remains.
    for (const auto& e : std::filesystem::directory_iterator(dir_)) {
      EXPECT_EQ(e.path().filename().string(), "probe.pi.gains");
    }
  }
}

}  // namespace
