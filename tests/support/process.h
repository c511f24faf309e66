#pragma once
// Child processes for tests: started with fork/exec, killed with the test (PR_SET_PDEATHSIG), their
// stdout and stderr captured to files that are removed with the object.
#include <sys/types.h>

#include <chrono>
#include <optional>
#include <string>
#include <vector>

namespace sintonia::testing {

class ChildProcess {
 public:
  // Starts `argv[0]` with `argv`. Aborts the test binary if fork/exec fails.
  explicit ChildProcess(std::vector<std::string> argv);
  ~ChildProcess();  // SIGKILLs the child if it still runs, removes the capture files
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  // The exit code, or 128 + signal; nullopt if still running after `timeout`.
  std::optional<int> wait(std::chrono::milliseconds timeout);
  // SIGTERM, then SIGKILL after `grace`; returns the exit status as wait() does.
  int stop(std::chrono::milliseconds grace = std::chrono::milliseconds(3000));
  void kill_hard();  // SIGKILL now, and reap
  pid_t pid() const { return pid_; }
  std::string out() const;  // captured stdout so far
  std::string err() const;  // captured stderr so far

 private:
  pid_t pid_ = -1;
  std::optional<int> status_;
  std::string out_path_;
  std::string err_path_;
};

// Path of a test helper binary built beside the test (SINTONIA_TEST_BIN_DIR).
std::string test_binary(const std::string& name);

// Resident set of a process in bytes (/proc/<pid>/status VmRSS); −1 when it cannot be read.
long resident_bytes(pid_t pid);

}  // namespace sintonia::testing
