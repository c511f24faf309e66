// Every wire type over real DDS, in separate processes: each vendor with itself (round trip) and
// each vendor with the other (interop), plus late joiners on keyed state. The reader always joins
// after the writer has published, so these are transient-local late-joiner checks too.
#include <dirent.h>
#include <gtest/gtest.h>

#include <set>
#include <string>

#include "domain.h"
#include "process.h"
#include "sintonia/wire/types.h"
#include "sintonia/transport/typed.h"

namespace sintonia::testing {
namespace {

using namespace std::chrono_literals;

std::set<std::string> shm_leftovers() {
  std::set<std::string> found;
  if (DIR* d = opendir("/dev/shm")) {
    while (dirent* e = readdir(d)) {
      const std::string n = e->d_name;
      if (n.rfind("fastrtps_", 0) == 0 || n.rfind("sem.fastrtps_", 0) == 0 || n.rfind("fast_datasharing_", 0) == 0) {
        found.insert(n);
      }
    }
    closedir(d);
  }
  return found;
}

struct ProbeRun {
  int exit_code;
  std::string output;
};

ProbeRun run_probe_pair(const std::string& write_mode, const std::string& read_mode, const std::string& writer_vendor,
                        const std::string& reader_vendor) {
  DomainLease lease;
  const std::string domain = std::to_string(lease.id());
  const std::string partition = "probe-" + std::to_string(getpid());
  auto args = [&](const std::string& mode, const std::string& vendor) {
    return std::vector<std::string>{test_binary("wire_probe"), mode, "--vendor", vendor, "--domain", domain,
                                    "--partition", partition, "--insecure"};
  };
  ChildProcess writer(args(write_mode, writer_vendor));
  const bool written = sintonia::transport::wait_until([&] { return writer.out().find("WRITTEN") != std::string::npos; }, 30s);
  if (!written) return {-1, "writer never published:\n" + writer.out() + writer.err()};
  ChildProcess reader(args(read_mode, reader_vendor));
  const auto rc = reader.wait(90s);
  const int writer_rc = writer.stop();
  std::string output = reader.out() + reader.err() + "\nwriter: " + writer.err();
  if (writer_rc != 0) return {-2, "writer exited " + std::to_string(writer_rc) + "\n" + output};
  return {rc.value_or(-3), output};
}

class WireMatrix : public ::testing::Test {
 protected:
  void SetUp() override { shm_before_ = shm_leftovers(); }
  void TearDown() override {
    std::set<std::string> added;
    for (auto& n : shm_leftovers()) if (!shm_before_.count(n)) added.insert(n);
    EXPECT_TRUE(added.empty()) << "shared-memory files left behind, e.g. /dev/shm/" << *added.begin();
  }
  void expect_all_types(const std::string& writer_vendor, const std::string& reader_vendor) {
    const ProbeRun run = run_probe_pair("write", "read", writer_vendor, reader_vendor);
    const std::string want = "VERIFIED " + std::to_string(3 * wire::kTypeCount) + "/" + std::to_string(3 * wire::kTypeCount);
    EXPECT_EQ(run.exit_code, 0) << run.output;
    EXPECT_NE(run.output.find(want), std::string::npos) << run.output;
  }
  void expect_live_state(const std::string& writer_vendor, const std::string& reader_vendor) {
    const ProbeRun run = run_probe_pair("state-write", "state-read", writer_vendor, reader_vendor);
    EXPECT_EQ(run.exit_code, 0) << run.output;
    EXPECT_NE(run.output.find("LIVE quad-1 v5"), std::string::npos) << run.output;
    EXPECT_NE(run.output.find("LIVE quad-2 v2"), std::string::npos) << run.output;
    EXPECT_NE(run.output.find("LIVE ups-1 v1"), std::string::npos) << run.output;
    EXPECT_EQ(run.output.find("STALE"), std::string::npos) << run.output;
  }

 private:
  std::set<std::string> shm_before_;
};

TEST_F(WireMatrix, RoundTripFast) { expect_all_types("fast", "fast"); }
TEST_F(WireMatrix, RoundTripCyclone) { expect_all_types("cyclone", "cyclone"); }
TEST_F(WireMatrix, InteropFastToCyclone) { expect_all_types("fast", "cyclone"); }
TEST_F(WireMatrix, InteropCycloneToFast) { expect_all_types("cyclone", "fast"); }

TEST_F(WireMatrix, LateJoinerGetsLiveStateFast) { expect_live_state("fast", "fast"); }
TEST_F(WireMatrix, LateJoinerGetsLiveStateCyclone) { expect_live_state("cyclone", "cyclone"); }
TEST_F(WireMatrix, LateJoinerInteropFastToCyclone) { expect_live_state("fast", "cyclone"); }
TEST_F(WireMatrix, LateJoinerInteropCycloneToFast) { expect_live_state("cyclone", "fast"); }

}  // namespace
}  // namespace sintonia::testing
