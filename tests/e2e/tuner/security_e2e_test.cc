// DDS Security end to end (issue 17), on Fast, Cyclone and mixed: the four daemons secured with the
// shipped PKI script's material, probed as an attacker would. A participant without certificates
// sees nothing and changes nothing; an observer reads but cannot request; an operator is what its
// certificate says, whatever its requests say; the demo cascade tunes secured as unsecured.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <sstream>

#include "tuner_system.h"

namespace sintonia::testing::loops {
namespace {

namespace fs = std::filesystem;

// One PKI for the whole test binary: the daemons' identities (their roles), the test's observer
// and two operators, of whom only alice is in the loop's allowed_requesters.
// (removed when the test binary exits)
const std::string& pki() {
  struct Pki {
    fs::path dir = fs::temp_directory_path() / ("sintonia-e2e-pki-" + std::to_string(getpid()));
    bool made = false;
    Pki() {
      fs::remove_all(dir);
      const std::string cmd = std::string(SINTONIA_PKI) + " " + dir.string() +
                              " add controller plantsim recorder tuner operator operator-alice operator-bob observer"
                              " >/dev/null";
      made = std::system(cmd.c_str()) == 0;
    }
    ~Pki() { fs::remove_all(dir); }
  };
  static const Pki pki;
  static const std::string dir = pki.made ? pki.dir.string() : std::string();
  return dir;
}

const std::string kAllowedConf = std::string(kRateConf) + "allowed_requesters = tuner operator-alice\n";

SystemOptions secured(std::string conf = kAllowedConf) {
  SystemOptions o;
  o.conf = std::move(conf);
  o.security = pki();
  o.me_identity = "observer";  // the test watches the gains as an observer
  return o;
}

const std::string kKey = "quad-t/rate";

// A security_probe run (a process of its own: Cyclone takes one identity per process and domain)
// as `identity`, secured or not; its "PROBE key=value" lines.
std::map<std::string, std::string> probe(System& sys, const std::string& vendor, const std::string& identity,
                                         bool insecure, std::vector<std::string> args) {
  std::vector<std::string> argv{SECURITY_PROBE_BIN};
  for (auto& a : args) argv.push_back(a);
  argv.insert(argv.end(), {"--vendor", vendor, "--domain", std::to_string(sys.fleet.lease.id()), "--partition",
                           sys.fleet.partition, "--identity", identity});
  for (auto& f : security_flags(insecure ? std::string() : pki())) argv.push_back(f);
  ChildProcess p(argv);
  EXPECT_EQ(p.wait(120s).value_or(-1), 0) << p.err();
  std::map<std::string, std::string> out;
  std::istringstream lines(p.out());
  for (std::string line; std::getline(lines, line);) {
    const auto at = line.find("PROBE ");
    const auto eq = line.find('=', at);
    if (at != std::string::npos && eq != std::string::npos) out[line.substr(at + 6, eq - at - 6)] = line.substr(eq + 1);
  }
  return out;
}

void expect_unchanged(System& sys, std::uint64_t version) {
  const auto s = sys.states->get(kKey);
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->active.version, version);
  if (version == 1) {
    EXPECT_EQ(s->active.values, std::vector<double>{0.0897});
  }
}

// Every probe of the outside probe report, from a participant without certificates.
void unauthenticated_sees_and_changes_nothing(const std::string& loops, const std::string& tuner, const std::string& cli) {
  ASSERT_FALSE(pki().empty()) << "the PKI script failed (openssl missing?)";
  System sys(loops, tuner, cli, secured());
  auto got = probe(sys, cli, "rogue", /*insecure=*/true, {"rogue"});
  EXPECT_EQ(got["gains_service"], "none") << "an unauthenticated participant matched the gains service";
  for (const char* request : {"stage", "commit", "experiment", "mode", "job"})
    EXPECT_EQ(got[request], "none") << request << " was answered";
  EXPECT_EQ(got["gain_states_read"], "0") << "an unauthenticated participant read the live GainState";
  EXPECT_EQ(got["batches_read"], "0") << "an unauthenticated participant read samples";
  std::this_thread::sleep_for(500ms);
  expect_unchanged(sys, 1);  // and the forged v999 never reached the observer
  const auto listed = sys.sintonia({"gains", "--json", "--timeout", "10"}, 30s);  // the operator's view
  EXPECT_EQ(listed.code, 0) << listed.err;
  EXPECT_EQ(number_at(document(listed.out), "version"), 1.0) << listed.out;
  sys.stop_all();
}

// An authenticated observer reads the gains and the samples; access control refuses it every
// request and every state writer, so it changes nothing either.
void observer_reads_but_cannot_request(const std::string& loops, const std::string& tuner, const std::string& cli) {
  ASSERT_FALSE(pki().empty());
  System sys(loops, tuner, cli, secured());
  auto got = probe(sys, cli, "observer", /*insecure=*/false, {"observer"});
  EXPECT_NE(got["gain_states_read"], "0");
  EXPECT_NE(got["batches_read"], "0");
  for (const char* endpoint : {"gains_requester", "tuning_requester", "gain_state_writer"}) {
    EXPECT_EQ(got[endpoint].rfind("refused ", 0), 0u) << endpoint << ": " << got[endpoint];
    EXPECT_NE(got[endpoint].find("Security"), std::string::npos) << endpoint << ": " << got[endpoint];
  }
  expect_unchanged(sys, 1);
  sys.stop_all();
}

std::vector<std::string> as(std::vector<std::string> args, const std::string& identity) {
  args.push_back("--identity");
  args.push_back(identity);
  return args;
}

// The requester is the certificate's identity: bob (an operator, not allowed on this loop) is
// refused naming himself, even when his request says "tuner"; alice's job and rollback go
// through, and the job's report and the gain history name the identities that were proven.
void operators_are_who_their_certificates_say(const std::string& loops, const std::string& tuner, const std::string& cli) {
  ASSERT_FALSE(pki().empty());
  System sys(loops, tuner, cli, secured());
  const auto bob_job = sys.sintonia(as(generic_job("job-bob"), "operator-bob"));
  EXPECT_NE(bob_job.code, 0) << bob_job.out;
  EXPECT_NE((bob_job.out + bob_job.err).find("requester 'operator-bob' is not allowed to change loop 'rate'"),
            std::string::npos)
      << bob_job.out << bob_job.err;
  expect_unchanged(sys, 1);

  const auto alice_job = sys.sintonia(as(generic_job("job-alice"), "operator-alice"));
  ASSERT_EQ(alice_job.code, 0) << alice_job.out << alice_job.err;
  EXPECT_EQ(at(document(slurp(sys.dir.path() + "/reports/job-alice/report.json")), "requester"), "operator-alice");
  ASSERT_TRUE(st::wait_until([&] { return sys.states->get(kKey)->active.version >= 2; }, 10s));
  const auto tuned = *sys.states->get(kKey);
  ASSERT_EQ(tuned.history_by.size(), tuned.history.size());
  EXPECT_EQ(tuned.history_by.back(), "tuner");  // the tuner committed alice's job

  const std::string v = std::to_string(tuned.active.version);
  auto bob = probe(sys, cli, "operator-bob", false, {"rollback", "--to", "1", "--expected", v});
  EXPECT_EQ(bob["rollback"], "STATUS_UNAUTHORIZED requester 'operator-bob' may not change the gains of loop 'quad-t.rate'");
  expect_unchanged(sys, tuned.active.version);
  auto alice = probe(sys, cli, "operator-alice", false, {"rollback", "--to", "1", "--expected", v});
  // Allowed on the loop, she may roll back; staging gains of her own is a tuner's.
  EXPECT_EQ(alice["stage"], "STATUS_UNAUTHORIZED requester 'operator-alice' may not stage, commit or lease gains: "
                            "only a tuner identity does (others may roll back)");
  EXPECT_EQ(alice["rollback"].rfind("STATUS_OK", 0), 0u) << alice["rollback"];
  ASSERT_TRUE(st::wait_until([&] { return sys.states->get(kKey)->active.version == tuned.active.version + 1; }, 10s));
  EXPECT_EQ(sys.states->get(kKey)->history_by.back(), "operator-alice");
  const auto history = sys.sintonia({"gains", "--history", "--asset", "quad-t", "--timeout", "10"}, 30s);
  EXPECT_NE(history.out.find(" by=-,tuner,operator-alice"), std::string::npos) << history.out << history.err;
  sys.stop_all();
}

// Revocation: the fleet runs with a CRL that revokes operator-bob (sintonia-pki revoke); bob keeps
// his certificate, key and permissions, and the old CRL, as an attacker would. He authenticates
// nowhere: no service answers him and he reads nothing.
void a_revoked_operator_is_shut_out(const std::string& vendor) {
  ASSERT_FALSE(pki().empty());
  const fs::path fleet_pki = fs::path(pki()).string() + "-revoked-" + vendor;
  fs::remove_all(fleet_pki);
  fs::copy(pki(), fleet_pki, fs::copy_options::recursive);
  ASSERT_EQ(std::system((std::string(SINTONIA_PKI) + " " + fleet_pki.string() + " revoke operator-bob >/dev/null").c_str()), 0);
  SystemOptions o = secured();
  o.security = fleet_pki.string();
  System sys(vendor, vendor, vendor, o);
  auto got = probe(sys, vendor, "operator-bob", /*insecure=*/false, {"rogue"});  // with his own, old material
  EXPECT_EQ(got["gains_service"], "none") << "a revoked identity matched the gains service";
  // Answered by nobody, or refused by his own permissions (an operator starts no experiments).
  for (const char* request : {"stage", "commit", "experiment", "mode", "job"})
    EXPECT_TRUE(got[request] == "none" || got[request].rfind("refused ", 0) == 0) << request << ": " << got[request];
  EXPECT_EQ(got["gain_states_read"], "0");
  EXPECT_EQ(got["batches_read"], "0");
  expect_unchanged(sys, 1);
  sys.stop_all();
  fs::remove_all(fleet_pki);
}

TEST(SecurityFast, ARevokedOperatorIsShutOut) { a_revoked_operator_is_shut_out("fast"); }
TEST(SecurityCyclone, ARevokedOperatorIsShutOut) { a_revoked_operator_is_shut_out("cyclone"); }

// The demo's cascade job (deploy/demo.sh) on the demo quadcopter, as the operator; its gains.
std::vector<double> cascade_gains(const std::string& vendor, bool secure) {
  SystemOptions o = demo_fleet(1);
  if (secure) {
    o.security = pki();
    o.me_identity = "observer";
  }
  System sys(vendor, vendor, vendor, o);
  const auto job = sys.sintonia(cascade_job("quad-1", "cascade"), 1200s);
  EXPECT_EQ(job.code, 0) << job.out << job.err;
  EXPECT_EQ(at(document(job.out), "final_phase"), "PHASE_DONE") << job.out;
  std::this_thread::sleep_for(500ms);  // the last GainStates
  std::vector<double> g;
  for (const char* loop : {"rate", "angle", "velocity"}) {
    const auto state = sys.states->get(std::string("quad-1/") + loop);
    EXPECT_TRUE(state.has_value()) << loop;
    if (state) g.insert(g.end(), state->active.values.begin(), state->active.values.end());
  }
  sys.stop_all();
  return g;
}

// Secured, the demo cascade ends DONE with the unsecured run's gains. Not bit for bit: experiments
// start at whatever step their command reaches the loop, and unsecured runs differ among
// themselves by up to 8e-4 relative (fleet_cascade_test.cc); secured runs must stay in that band.
void cascade_tunes_as_unsecured(const std::string& vendor) {
  ASSERT_FALSE(pki().empty());
  const std::vector<double> open = cascade_gains("fast", false);
  const std::vector<double> secured_gains = cascade_gains(vendor, true);
  ASSERT_EQ(secured_gains.size(), open.size());
  for (std::size_t i = 0; i < open.size(); ++i) {
    std::printf("gain %zu: unsecured %.9g, secured (%s) %.9g\n", i, open[i], vendor.c_str(), secured_gains[i]);
    EXPECT_LT(std::abs(secured_gains[i] - open[i]), 1e-3 * std::abs(open[i])) << i;
  }
}

TEST(SecurityFast, TheDemoCascadeTunesAsUnsecured) { cascade_tunes_as_unsecured("fast"); }
TEST(SecurityCyclone, TheDemoCascadeTunesAsUnsecured) { cascade_tunes_as_unsecured("cyclone"); }

TEST(SecurityFast, UnauthenticatedParticipantSeesNothingAndChangesNothing) {
  unauthenticated_sees_and_changes_nothing("fast", "fast", "fast");
}
TEST(SecurityCyclone, UnauthenticatedParticipantSeesNothingAndChangesNothing) {
  unauthenticated_sees_and_changes_nothing("cyclone", "cyclone", "cyclone");
}
// Fast DDS 2.9.1 (Debian bookworm) and Cyclone 0.10.2 authenticate each other only when Cyclone
// begins the handshake: as the initiator, Fast proposes DH+MODP-2048-256 and sends its public key
// in an encoding Cyclone cannot read ("Failed to convert octet sequence to ASN1 integer";
// eProsima/Fast-DDS#3802, fixed by a preferred_key_agreement property after 2.14). Which side
// begins depends on the two participants' GUIDs, which DDS Security derives from the certificate
// subjects, so a secured fleet mixing the vendors works for some pairs of identities only. Measured
// and explained in docs/dds-interop.md; these run when SINTONIA_SECURED_MIXED=1 (to recheck after
// a package upgrade).
bool mixed_secured() {
  const char* s = std::getenv("SINTONIA_SECURED_MIXED");
  return s && std::string(s) == "1";
}
constexpr const char* kMixedSkip =
    "secured Fast<->Cyclone fails the handshake when Fast DDS 2.9 initiates it (docs/dds-interop.md); "
    "SINTONIA_SECURED_MIXED=1 runs it";

TEST(SecurityMixed, UnauthenticatedParticipantSeesNothingAndChangesNothing) {
  if (!mixed_secured()) GTEST_SKIP() << kMixedSkip;
  unauthenticated_sees_and_changes_nothing("cyclone", "fast", "fast");
}
TEST(SecurityFast, ObserverReadsButCannotRequest) { observer_reads_but_cannot_request("fast", "fast", "fast"); }
TEST(SecurityCyclone, ObserverReadsButCannotRequest) {
  observer_reads_but_cannot_request("cyclone", "cyclone", "cyclone");
}
TEST(SecurityMixed, ObserverReadsButCannotRequest) {
  if (!mixed_secured()) GTEST_SKIP() << kMixedSkip;
  observer_reads_but_cannot_request("cyclone", "fast", "fast");
}
TEST(SecurityFast, OperatorsAreWhoTheirCertificatesSay) {
  operators_are_who_their_certificates_say("fast", "fast", "fast");
}
TEST(SecurityCyclone, OperatorsAreWhoTheirCertificatesSay) {
  operators_are_who_their_certificates_say("cyclone", "cyclone", "cyclone");
}
TEST(SecurityMixed, OperatorsAreWhoTheirCertificatesSay) {
  if (!mixed_secured()) GTEST_SKIP() << kMixedSkip;
  operators_are_who_their_certificates_say("cyclone", "fast", "fast");
}

}  // namespace
}  // namespace sintonia::testing::loops
