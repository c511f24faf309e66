#include "sintonia/daemon/daemon.h"
#include "sintonia/daemon/run.h"
#include "sintonia/daemon/systemd_notify.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "notify_socket.h"
#include "sintonia/transport/inproc_transport.h"
#include "sintonia/transport/transport.h"

namespace sintonia::daemon {
namespace {

// run() with a service whose body records what it was given; the inproc transport needs no DDS.
struct Probe {
  std::string config;
  double wait_s = 0;
  bool configured = false, served = false;
  std::string partition;
  Service service() {
    Service s;
    s.program = "sintonia-probe";
    s.synopsis = "--config FILE [transport flags]";
    s.flags = [this](CLI::App& app) {
      app.add_option("--config", config, "a file");
      app.add_option_function<std::string>("--wait-s", [this](const std::string& v) { wait_s = cli_args::number("--wait-s", v); });
    };
    s.configure = [this] {
      if (config.empty()) throw std::invalid_argument("--config FILE is required");
      configured = true;
    };
    s.serve = [this](transport::Config& t) {
      served = true;
      partition = t.partition;
      if (config == "late") throw std::invalid_argument("late");
      if (config == "broken") throw transport::TransportError("no transport");
      return 0;
    };
    return s;
  }
  int run(std::vector<std::string> args) {
    args.insert(args.begin(), "sintonia-probe");
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    return daemon::run(service(), static_cast<int>(argv.size()), argv.data());
  }
};

TEST(DaemonRun, ReadsTheTransportAndTheServiceFlagsThenServes) {
  Probe p;
  EXPECT_EQ(p.run({"--config", "f.conf", "--partition", "p7", "--wait-s", "2.5", "--vendor", "inproc"}), 0);
  EXPECT_EQ(p.config, "f.conf");
  EXPECT_EQ(p.wait_s, 2.5);
  EXPECT_EQ(p.partition, "p7");
  EXPECT_TRUE(p.configured && p.served);
}

TEST(DaemonRun, ExitCodesNameWhatIsWrong) {
  const auto run = [](std::vector<std::string> args, Probe& p) {
    ::testing::internal::CaptureStderr();
    const int code = p.run(std::move(args));
    return std::make_pair(code, ::testing::internal::GetCapturedStderr());
  };
  const std::vector<std::pair<std::vector<std::string>, std::string>> usage{
      {{"--bogus", "1"}, "sintonia-probe: unknown flag --bogus\n"},
      {{"--config"}, "sintonia-probe: --config needs a value\n"},
      {{"stray"}, "sintonia-probe: unexpected argument \"stray\"\n"},
      {{"--config", "x", "--wait-s", "1e999"}, "sintonia-probe: --wait-s must be a finite number (got \"1e999\")\n"},
      {{"--config", "x", "--domain", "300"}, "sintonia-probe: --domain must be an integer in 0..232 (got '300')\n"},
      {{}, "sintonia-probe: --config FILE is required\n"},
      {{"--config", "late"}, "sintonia-probe: late\n"},
  };
  for (const auto& [args, message] : usage) {
    Probe p;
    EXPECT_EQ(run(args, p), std::make_pair(2, message));
  }
  Probe broken;
  EXPECT_EQ(run({"--config", "broken"}, broken), std::make_pair(1, std::string("sintonia-probe: no transport\n")));
}

TEST(DaemonRun, HelpAndVersionPrintAndExitWithoutServing) {
  for (const char* flag : {"--help", "-h", "--version"}) {
    Probe p;
    ::testing::internal::CaptureStdout();
    EXPECT_EQ(p.run({"--config", "x", flag}), 0);
    const std::string out = ::testing::internal::GetCapturedStdout();
    EXPECT_FALSE(p.configured || p.served) << flag;
    if (std::string(flag) == "--version") {
      EXPECT_EQ(out, std::string("sintonia-probe ") + SINTONIA_VERSION + "\n");
    } else {
      EXPECT_EQ(out.rfind("usage: sintonia-probe --config FILE [transport flags]\n", 0), 0u) << out;
      for (const char* f : {"--config", "--vendor", "--domain", "--partition", "--dds-config", "transport flags"})
        EXPECT_NE(out.find(f), std::string::npos) << f << "\n" << out;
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


TEST(SystemdNotify, ReadyTellsSystemdTheReadyLine) {
  EXPECT_FALSE(notify("READY=1"));  // no NOTIFY_SOCKET: nothing, no error
  for (const std::string& path : {"/tmp/sintonia-notify-" + std::to_string(::getpid()), std::string("@sintonia-notify-test")}) {
    testing::NotifySocket systemd(path);
    ready("READY test loops=3");
    EXPECT_EQ(systemd.next(), "READY=1\nSTATUS=READY test loops=3") << path;
    EXPECT_TRUE(notify("STOPPING=1"));
    EXPECT_EQ(systemd.next(), "STOPPING=1");
  }
}

TEST(SystemdNotify, TheWatchdogPingsAtHalfThePeriodOnlyForThisProcess) {
  testing::NotifySocket systemd("/tmp/sintonia-watchdog-" + std::to_string(::getpid()));
  ::setenv("WATCHDOG_USEC", "200000", 1);
  ::setenv("WATCHDOG_PID", std::to_string(::getpid()).c_str(), 1);
  Watchdog dog;
  ASSERT_TRUE(dog.enabled());
  dog.tick();
  dog.tick();  // within the 100 ms: no second ping
  EXPECT_EQ(systemd.next(), "WATCHDOG=1");
  EXPECT_EQ(systemd.next(), "");
  usleep(120000);
  dog.tick();
  EXPECT_EQ(systemd.next(), "WATCHDOG=1");
  ::setenv("WATCHDOG_PID", std::to_string(::getpid() + 1).c_str(), 1);  // another process's watchdog
  EXPECT_FALSE(Watchdog().enabled());
  ::unsetenv("WATCHDOG_PID");
  ::unsetenv("WATCHDOG_USEC");
  EXPECT_FALSE(Watchdog().enabled());
}

}  // namespace
}  // namespace sintonia::daemon
