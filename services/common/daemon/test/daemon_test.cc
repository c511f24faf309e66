#include "sintonia/daemon/daemon.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <unistd.h>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "sintonia/transport/inproc_transport.h"

namespace sintonia::daemon {
namespace {

TEST(DaemonFlags, ParsesKnownFlagsAndNamesWhatIsWrong) {
  const auto v = parse_flags({"--config", "f.conf", "--steps", "10"}, {"--config", "--steps", "--clock"});
  ASSERT_TRUE(v);
  EXPECT_EQ(v->at("--config"), "f.conf");
  EXPECT_EQ(v->at("--steps"), "10");
  EXPECT_EQ(v->count("--clock"), 0u);
  EXPECT_FALSE(parse_flags({"--config", "x", "-h"}, {"--config"}));
  EXPECT_FALSE(parse_flags({"--help"}, {}));
  const auto message = [](const std::vector<std::string>& args) {
    try {
      parse_flags(args, {"--config"});
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(message({"--bogus", "1"}), "unknown flag --bogus");
  EXPECT_EQ(message({"--config"}), "--config needs a value");
  EXPECT_EQ(message({"stray"}), "unexpected argument \"stray\"");
}

TEST(DaemonFlags, NumbersMustBeWholeAndFinite) {
  EXPECT_EQ(parse_number("--steps", "250"), 250.0);
  EXPECT_EQ(parse_number("--s", "-1.5e-3"), -1.5e-3);
  for (const char* bad : {"", "12x", "nan", "inf", "1e999", "x"}) {
    try {
      parse_number("--steps", bad);
      ADD_FAILURE() << bad;
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()), std::string("--steps must be a number (got \"") + bad + "\")");
    }
  }
}

// A regular file stands in for /dev/cpu_dma_latency: the request is the bound as a binary int32.
TEST(DaemonCpuLatency, WritesTheBoundAsAnInt32AndNamesTheDeviceOnError) {
  const auto path = std::filesystem::temp_directory_path() / ("cpu_latency_" + std::to_string(::getpid()));
  std::ofstream(path).close();
  {
    CpuLatencyRequest r(7, path.string());
    std::ifstream in(path, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    ASSERT_EQ(bytes.size(), 4u);
    std::int32_t v = 0;
    std::memcpy(&v, bytes.data(), 4);
    EXPECT_EQ(v, 7);
  }
  std::filesystem::remove(path);
  const auto message = [](std::int32_t us, const std::string& device) {
    try {
      CpuLatencyRequest r(us, device);
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("(no exception)");
  };
  EXPECT_EQ(message(0, "/nonexistent/cpu_dma_latency"),
            "cannot open /nonexistent/cpu_dma_latency: No such file or directory");
  EXPECT_EQ(message(-1, "/dev/null"), "cpu latency must be >= 0 us (got -1)");
  EXPECT_EQ(parse_cpu_latency_us("0"), 0);
  EXPECT_EQ(parse_cpu_latency_us("50"), 50);
  for (const char* bad : {"-1", "2.5", "soon", "1e7"}) {
    try {
      parse_cpu_latency_us(bad);
      ADD_FAILURE() << bad;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("--cpu-latency-us must"), std::string::npos) << e.what();
    }
  }
}

TEST(DaemonHeartbeat, PublishesAtOnceThenOnceASecond) {
  transport::Config c;
  c.backend = transport::Backend::kInproc;
  c.partition = "heartbeat-test";
  auto t = transport::make_inproc_transport(c);
  std::vector<wire::Heartbeat> got;
  transport::Subscription<wire::Heartbeat> sub(*t, transport::topics::heartbeats(),
                                               [&](const wire::Heartbeat& h) { got.push_back(h); });
  Heartbeat hb(*t, "ctl-7", "controller", "inproc");
  int collected = 0;
  const auto collect = [&] {
    ++collected;
    return std::vector<wire::NamedValue>{{"steps", 3.0}};
  };
  hb.tick(collect);
  hb.tick(collect);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(collected, 1);  // counters are gathered only for a beat
  EXPECT_EQ(got[0].service_id, "ctl-7");
  EXPECT_EQ(got[0].service_kind, "controller");
  EXPECT_EQ(got[0].seq, 0u);
  ASSERT_EQ(got[0].counters.size(), 1u);
  EXPECT_EQ(got[0].counters[0].value, 3.0);
  EXPECT_GT(got[0].stamp_ns, 0);
  EXPECT_LE(got[0].started_ns, got[0].stamp_ns);
}

}  // namespace
}  // namespace sintonia::daemon
