// `sintonia gains`, `sintonia rollback` and `sintonia mode` as an operator runs them: through the `sintonia` front
// end, as separate processes over DDS, against a real sintonia-controller stepped by a real-time
// sintonia-plantsim. Each vendor alone, and mixed (Interop: the command on one vendor, the daemons
// on the other). The JSON documents are read back by Python's json module (an independent parser).
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "harness.h"
#include "sintonia/ops/ops.h"
#include "sintonia/text/text.h"

namespace sintonia::testing::loops {
namespace {

// One quadcopter whose rate loop has two gains; only ops-alice (and the test) may change them.
constexpr const char* kConf = R"(
[plant quad-a]
kind = quadcopter
ts_s = 0.0041

[asset quad-a]
levels = rate
reference = square
reference_amplitude = 1
reference_period_s = 0.2
batch = 50

[loop quad-a rate]
structure = linear_tf
ts_s = 0.0041
linear_tf_den = 1 0
linear_tf_basis = 1 0 ; 0 1
gains = rho1 rho2
initial = 0.03 0.005
min = 0 -0.02
max = 0.1 0.02
u_min = -1000000
u_max = 1000000
measure = 0
allowed_requesters = ops-alice loops-test
)";

// kConf plus a quadcopter roll cascade with flight modes.
const std::string kModeConf = std::string(kConf) + R"(
[plant quad-m]
kind = quadcopter
ts_s = 0.0041

[asset quad-m]
levels = velocity angle rate
cascade = quad_roll
reference = constant
reference_offset = 0.05

[loop quad-m velocity]
structure = pi
ts_s = 0.0041
gains = rho varrho
initial = 0.2361 0.001273
min = 0 0
max = 2 0.1
u_min = -0.5
u_max = 0.5
measure = 2

[loop quad-m angle]
structure = p
ts_s = 0.0041
gains = kp
initial = 5.1049
min = 0
max = 20
u_min = -10
u_max = 10
measure = 1

[loop quad-m rate]
structure = p
ts_s = 0.0041
gains = kp
initial = 0.0897
min = 0
max = 1
measure = 0
)";

const std::vector<double> kV1{0.03, 0.005}, kV2{0.04, 0.001}, kV3{0.05, 0.002};

struct CommandRun {
  int code = -1;
  std::string out, err;
};

// Reads a JSON document with Python and prints the fields a test compares, one "name=value" a line.
std::map<std::string, std::string> python_fields(const TempDir& dir, const std::string& json, const std::string& script) {
  static int n = 0;
  const std::string path = dir.write("doc" + std::to_string(n++) + ".json", json);
  const std::string py = dir.write("read" + std::to_string(n++) + ".py",
                                   "import json, sys\nd = json.load(open(sys.argv[1]))\n" + script);
  ChildProcess p({PYTHON3_BIN, py, path});
  const auto rc = p.wait(30s);
  EXPECT_EQ(rc.value_or(-1), 0) << "python could not read the document:\n" << json << "\n" << p.err();
  std::map<std::string, std::string> fields;
  std::istringstream lines(p.out());
  for (std::string line; std::getline(lines, line);) {
    const auto eq = line.find('=');
    if (eq != std::string::npos) fields[line.substr(0, eq)] = line.substr(eq + 1);
  }
  return fields;
}

class OpsCommands {
 public:
  OpsCommands(const std::string& cli_vendor, const std::string& daemon_vendor, const std::string& conf = kConf)
      : cli_vendor_(cli_vendor), daemon_vendor_(daemon_vendor) {
    fleet_.config_path = dir_.write("fleet.conf", conf);
    me_ = fleet_.participant(daemon_vendor);
    states_ = std::make_unique<GainStateWatch>(*me_);
    samples_ = std::make_unique<SampleRecorder>(*me_);
    gains_ = std::make_unique<GainClient>(*me_, st::topics::kServiceGains);
  }
  ~OpsCommands() {
    if (plantsim_) plantsim_->stop();
    if (controller_) controller_->stop();
  }
  void start() {
    controller_ = fleet_.controller(daemon_vendor_, {"--state-dir", dir_.path() + "/state"});
    ASSERT_TRUE(wait_for_output(*controller_, "READY", 30s)) << controller_->err();
    ASSERT_TRUE(gains_->wait_for_service(30s));
    plantsim_ = fleet_.plantsim(daemon_vendor_, {"--clock", "realtime", "--duration-s", "600"});
    ASSERT_TRUE(wait_for_output(*plantsim_, "READY", 30s)) << plantsim_->err();
    // The loop steps (a commit names the step it applies from only on a running loop).
    ASSERT_TRUE(st::wait_until([&] { return samples_->samples("quad-a/rate") >= 100; }, 30s))
        << plantsim_->err() << controller_->err();
  }
  // Stages and commits `values` over the gains service, as a tuner would.
  void commit(const std::vector<double>& values, std::uint64_t expected) {
    const auto staged = gains_->call(stage_request("quad-a", "rate", values, expected), 10s);
    ASSERT_TRUE(staged.has_value());
    ASSERT_EQ(staged->rep.status, wire::ReplyStatus::STATUS_OK) << staged->rep.reason;
    const auto committed = gains_->call(commit_request("quad-a", "rate", expected, *staged), 10s);
    ASSERT_TRUE(committed.has_value());
    ASSERT_EQ(committed->rep.status, wire::ReplyStatus::STATUS_OK) << committed->rep.reason;
    ASSERT_EQ(committed->active_version, expected + 1);
    ASSERT_GE(committed->effective_step, 0) << "the loop is not stepping";
  }
  // Runs `sintonia <args> <transport flags>` and waits for it.
  CommandRun sintonia(std::vector<std::string> args) {
    std::vector<std::string> argv{SINTONIA_CLI_BIN};
    for (auto& a : args) argv.push_back(a);
    for (auto& a : fleet_.transport_args(cli_vendor_)) argv.push_back(a);
    ChildProcess p(argv);
    CommandRun r;
    r.code = p.wait(60s).value_or(-1);
    r.out = p.out();
    r.err = p.err();
    return r;
  }
  wire::GainState live() {
    const auto s = states_->get("quad-a/rate");
    EXPECT_TRUE(s.has_value());
    return s.value_or(wire::GainState{});
  }
  std::optional<wire::GainState> gain_state(const std::string& key) { return states_->get(key); }
  bool live_version_is(std::uint64_t v) {
    return st::wait_until([&] { auto s = states_->get("quad-a/rate"); return s && s->active.version == v; }, 10s);
  }
  const TempDir& dir() const { return dir_; }

 private:
  std::string cli_vendor_, daemon_vendor_;
  TempDir dir_;
  Fleet fleet_;
  std::unique_ptr<st::Transport> me_;
  std::unique_ptr<GainStateWatch> states_;
  std::unique_ptr<SampleRecorder> samples_;
  std::unique_ptr<GainClient> gains_;
  std::unique_ptr<ChildProcess> controller_, plantsim_;
};

std::string csv(const std::vector<double>& v) {
  std::string s;
  for (double x : v) s += (s.empty() ? "" : ",") + sintonia::text::num(x);
  return s;
}

constexpr const char* kGainsFields = R"(
for l in d["loops"]:
    k = l["asset_id"] + "/" + l["loop_id"]
    print(k + ".version=" + str(l["version"]))
    print(k + ".hash=" + l["hash"])
    print(k + ".values=" + ",".join(repr(v) for v in l["values"]))
    print(k + ".gains=" + ",".join(n + ":" + repr(v) for n, v in l["gains"].items()))
    print(k + ".history=" + ",".join(str(v) for v in l["history"]))
    print(k + ".staged=" + str(l["staged_version"]))
    print(k + ".since=" + str(l["active_since_step"]))
print("count=" + str(len(d["loops"])))
)";

constexpr const char* kRollbackFields = R"(
for k in ["ok", "status", "previous_version", "active_version", "effective_step", "verified"]:
    print(k + "=" + str(d.get(k)))
print("live.version=" + str(d["live"]["version"]))
print("live.values=" + ",".join(repr(v) for v in d["live"]["values"]))
)";

void gains_and_rollback(const std::string& cli_vendor, const std::string& daemon_vendor) {
  OpsCommands ops(cli_vendor, daemon_vendor);
  ASSERT_NO_FATAL_FAILURE(ops.start());
  ASSERT_NO_FATAL_FAILURE(ops.commit(kV2, 1));
  ASSERT_NO_FATAL_FAILURE(ops.commit(kV3, 2));
  ASSERT_TRUE(ops.live_version_is(3));
  const wire::GainState v3 = ops.live();

  // `sintonia gains --json`: every loop, as the live GainState says.
  const CommandRun g = ops.sintonia({"gains", "--json", "--history", "--timeout", "20"});
  ASSERT_EQ(g.code, 0) << g.err;
  auto f = python_fields(ops.dir(), g.out, kGainsFields);
  EXPECT_EQ(f["count"], "1");
  EXPECT_EQ(f["quad-a/rate.version"], "3");
  EXPECT_EQ(f["quad-a/rate.values"], csv(kV3));
  EXPECT_EQ(f["quad-a/rate.gains"], "rho1:" + sintonia::text::num(kV3[0]) + ",rho2:" + sintonia::text::num(kV3[1]));
  EXPECT_EQ(f["quad-a/rate.history"], "1,2,3");
  EXPECT_EQ(f["quad-a/rate.staged"], "None");
  EXPECT_EQ(f["quad-a/rate.hash"], ops::format_hash(v3.active.hash));
  EXPECT_EQ(f["quad-a/rate.since"], std::to_string(v3.active_since_step));
  EXPECT_GT(v3.active_since_step, 0);

  // `sintonia rollback --to 1`: version 1's values come back as version 4 (versions only grow).
  const CommandRun r = ops.sintonia({"rollback", "--asset", "quad-a", "--loop", "rate", "--to", "1", "--identity",
                              "ops-alice", "--json", "--timeout", "20"});
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  auto rf = python_fields(ops.dir(), r.out, kRollbackFields);
  EXPECT_EQ(rf["ok"], "True");
  EXPECT_EQ(rf["status"], "STATUS_OK");
  EXPECT_EQ(rf["previous_version"], "3");
  EXPECT_EQ(rf["active_version"], "4");
  EXPECT_EQ(rf["verified"], "True");
  EXPECT_EQ(rf["live.version"], "4");
  EXPECT_EQ(rf["live.values"], csv(kV1));
  ASSERT_TRUE(ops.live_version_is(4));
  const wire::GainState v4 = ops.live();
  EXPECT_EQ(v4.active.values, kV1);
  EXPECT_EQ(v4.history, (std::vector<std::uint64_t>{1, 2, 3, 4}));
  EXPECT_EQ(rf["effective_step"], std::to_string(v4.active_since_step));
  EXPECT_GT(v4.active_since_step, v3.active_since_step);

  // Text form of one loop.
  const CommandRun t = ops.sintonia({"gains", "--asset", "quad-a", "--loop", "rate", "--history", "--timeout", "20"});
  ASSERT_EQ(t.code, 0) << t.err;
  EXPECT_EQ(t.out, "quad-a/rate version=4 hash=" + ops::format_hash(v4.active.hash) +
                       " class=CTRL_LINEAR_TF rho1=0.03 rho2=0.005 since_step=" + std::to_string(v4.active_since_step) +
                       " staged=none history=1,2,3,4 by=-,loops-test,loops-test,ops-alice\n");
}

void refusals_change_nothing(const std::string& cli_vendor, const std::string& daemon_vendor) {
  OpsCommands ops(cli_vendor, daemon_vendor);
  ASSERT_NO_FATAL_FAILURE(ops.start());
  ASSERT_NO_FATAL_FAILURE(ops.commit(kV2, 1));
  ASSERT_TRUE(ops.live_version_is(2));
  const std::vector<std::string> base{"rollback", "--asset", "quad-a", "--timeout", "5"};
  auto rollback = [&](std::vector<std::string> extra) {
    std::vector<std::string> a = base;
    for (auto& e : extra) a.push_back(e);
    return ops.sintonia(a);
  };
  struct Case {
    std::vector<std::string> extra;
    std::string status, reason;
  };
  const std::vector<Case> cases{
      {{"--loop", "nope", "--to", "1", "--identity", "ops-alice"}, "STATUS_NOT_FOUND",
       "asset_id/loop_id 'quad-a/nope' is not hosted by controller"},
      {{"--loop", "rate", "--to", "9", "--identity", "ops-alice"}, "STATUS_NOT_FOUND",
       "target_version must be a committed version of loop 'quad-a.rate' in [1, 2] (got 9)"},
      {{"--loop", "rate", "--to", "1", "--identity", "mallory"}, "STATUS_UNAUTHORIZED",
       "requester 'mallory' may not change the gains of loop 'quad-a.rate'"},
      {{"--loop", "rate", "--to", "1", "--expected", "1", "--identity", "ops-alice"}, "STATUS_REJECTED",
       "expected_version must be the active version 2 of loop 'quad-a.rate' (got 1)"},
  };
  for (const Case& c : cases) {
    const CommandRun r = rollback(c.extra);
    EXPECT_EQ(r.code, 1) << c.extra[1] << ": " << r.out << r.err;
    EXPECT_NE(r.err.find("refused (" + c.status + "): " + c.reason), std::string::npos) << r.err;
    // One line, after the transport's warning that these runs are --insecure.
    const std::string warning = "warning: DDS Security is off (--insecure)";
    ASSERT_EQ(r.err.rfind(warning, 0), 0u) << r.err;
    const std::string error = r.err.substr(r.err.find('\n') + 1);
    EXPECT_EQ(error.find('\n'), error.size() - 1) << "one line: " << error;
    EXPECT_TRUE(r.out.empty()) << r.out;
  }
  // The live state is what it was: version 2, no new history.
  const wire::GainState s = ops.live();
  EXPECT_EQ(s.active.version, 2u);
  EXPECT_EQ(s.active.values, kV2);
  EXPECT_EQ(s.history, (std::vector<std::uint64_t>{1, 2}));

  // An asset nobody publishes: exit 1, said so.
  const CommandRun g = ops.sintonia({"gains", "--asset", "nope", "--timeout", "2"});
  EXPECT_EQ(g.code, 1) << g.out << g.err;
  EXPECT_NE(g.err.find("unknown asset 'nope': no gain state received for it within 2 s"), std::string::npos) << g.err;
  // Usage: exit 2 with the flag named.
  const CommandRun u = ops.sintonia({"rollback", "--asset", "quad-a", "--loop", "rate"});
  EXPECT_EQ(u.code, 2);
  EXPECT_EQ(u.err, "sintonia rollback: --to VERSION is required\n");
  const CommandRun v = ops.sintonia({"gains", "--domain", "999"});
  EXPECT_EQ(v.code, 2);
  EXPECT_EQ(v.err, "sintonia gains: --domain must be an integer in 0..232 (got '999')\n");
}

constexpr const char* kModeFields = R"(
for k in ["ok", "status", "requested", "effective_step", "verified"]:
    print(k + "=" + str(d.get(k)))
print("live.mode=" + str(d["live"]["mode"]))
print("live.since_step=" + str(d["live"]["since_step"]))
)";

void flight_mode(const std::string& cli_vendor, const std::string& daemon_vendor) {
  OpsCommands ops(cli_vendor, daemon_vendor, kModeConf);
  ASSERT_NO_FATAL_FAILURE(ops.start());
  // The live mode: the configured one (position), since the first step, from which the initial
  // gains run too.
  std::optional<wire::GainState> first;
  ASSERT_TRUE(st::wait_until([&] { first = ops.gain_state("quad-m/rate"); return first && first->active_since_step >= 0; }, 10s));
  const CommandRun q = ops.sintonia({"mode", "quad-m", "--timeout", "20"});
  ASSERT_EQ(q.code, 0) << q.err;
  EXPECT_EQ(q.out, "quad-m: mode position since step " + std::to_string(first->active_since_step) + "\n");

  const CommandRun s = ops.sintonia({"mode", "quad-m", "stabilized", "--json", "--timeout", "20"});
  ASSERT_EQ(s.code, 0) << s.out << s.err;
  auto f = python_fields(ops.dir(), s.out, kModeFields);
  EXPECT_EQ(f["ok"], "True");
  EXPECT_EQ(f["status"], "STATUS_OK");
  EXPECT_EQ(f["requested"], "stabilized");
  EXPECT_EQ(f["verified"], "True");
  EXPECT_EQ(f["live.mode"], "stabilized");
  EXPECT_EQ(f["live.since_step"], f["effective_step"]);
  EXPECT_GT(std::stoll(f["effective_step"]), 0);

  // Refusals: exit 1 with the controller's reason on one line; the live mode is unchanged.
  const CommandRun chain = ops.sintonia({"mode", "quad-a", "rate", "--timeout", "5"});
  EXPECT_EQ(chain.code, 1) << chain.out << chain.err;
  EXPECT_NE(chain.err.find("quad-a: mode rate refused (STATUS_REJECTED): asset 'quad-a' has no flight modes"),
            std::string::npos)
      << chain.err;
  const CommandRun unknown = ops.sintonia({"mode", "nope", "rate", "--timeout", "5"});
  EXPECT_EQ(unknown.code, 1) << unknown.out << unknown.err;
  EXPECT_NE(unknown.err.find("nope: mode rate refused (STATUS_NOT_FOUND): asset_id 'nope' is not hosted by"),
            std::string::npos)
      << unknown.err;
  const CommandRun after = ops.sintonia({"mode", "quad-m", "--timeout", "20"});
  ASSERT_EQ(after.code, 0) << after.err;
  EXPECT_EQ(after.out, "quad-m: mode stabilized since step " + f["live.since_step"] + "\n");
  // Usage: exit 2 naming what is wrong; --help exits 0.
  const CommandRun u = ops.sintonia({"mode", "quad-m", "acro"});
  EXPECT_EQ(u.code, 2);
  EXPECT_EQ(u.err, "sintonia mode: MODE must be rate, stabilized or position (got 'acro')\n");
  const CommandRun h = ops.sintonia({"mode", "--help"});
  EXPECT_EQ(h.code, 0) << h.err;
  EXPECT_NE(h.out.find("usage: sintonia mode ASSET"), std::string::npos) << h.out;
  EXPECT_NE(h.out.find("exit codes:"), std::string::npos);
}

TEST(OpsFast, FlightMode) { flight_mode("fast", "fast"); }
TEST(OpsInterop, FlightModeCycloneCommandFastDaemons) { flight_mode("cyclone", "fast"); }

TEST(OpsFast, GainsAndRollback) { gains_and_rollback("fast", "fast"); }
TEST(OpsCyclone, GainsAndRollback) { gains_and_rollback("cyclone", "cyclone"); }
TEST(OpsInterop, FastCommandsCycloneDaemons) { gains_and_rollback("fast", "cyclone"); }
TEST(OpsInterop, CycloneCommandsFastDaemons) { gains_and_rollback("cyclone", "fast"); }

TEST(OpsFast, RefusalsExitOneWithTheReasonAndChangeNothing) { refusals_change_nothing("fast", "fast"); }
TEST(OpsCyclone, RefusalsExitOneWithTheReasonAndChangeNothing) { refusals_change_nothing("cyclone", "cyclone"); }
TEST(OpsInterop, RefusalsFastCommandsCycloneDaemons) { refusals_change_nothing("fast", "cyclone"); }

// Without a controller: gains times out (3), rollback finds no service (3); --help exits 0.
TEST(OpsCyclone, NoControllerTimesOutAndHelpExitsZero) {
  OpsCommands ops("cyclone", "cyclone");
  const CommandRun g = ops.sintonia({"gains", "--timeout", "1"});
  EXPECT_EQ(g.code, 3) << g.err;
  EXPECT_NE(g.err.find("no gain state received within 1 s"), std::string::npos) << g.err;
  const CommandRun r = ops.sintonia({"rollback", "--asset", "a", "--loop", "l", "--to", "1", "--timeout", "1"});
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_NE(r.err.find("no gains service"), std::string::npos) << r.err;
  for (const char* cmd : {"gains", "rollback"}) {
    const CommandRun h = ops.sintonia({cmd, "--help"});
    EXPECT_EQ(h.code, 0) << h.err;
    EXPECT_NE(h.out.find(std::string("usage: sintonia ") + cmd), std::string::npos) << h.out;
    EXPECT_NE(h.out.find("exit codes:"), std::string::npos);
    EXPECT_NE(h.out.find("--dds-config FILE"), std::string::npos);
  }
}

}  // namespace
}  // namespace sintonia::testing::loops
