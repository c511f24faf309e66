// DDS Security material (deploy/security): the checks made before a vendor sees the files, and a
// daemon or CLI refusing to start on bad material with one line naming the file. The material is
// made by the shipped script, then broken as an operator's mistake or an attacker would break it.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "process.h"
#include "sintonia/transport/security.h"
#include "sintonia/transport/transport.h"

namespace {

namespace fs = std::filesystem;
using sintonia::transport::check_security;
using sintonia::transport::TransportError;
using namespace std::chrono_literals;

int sh(const std::string& command) { return std::system(("set -e; " + command + " >/dev/null 2>&1").c_str()); }

std::string slurp(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

class SecurityMaterial : public ::testing::Test {
 protected:
  // Two independent PKIs: `good`, and `other` (another operator's CAs).
  static void SetUpTestSuite() {
    root_ = fs::temp_directory_path() / ("sintonia-security-" + std::to_string(getpid()));
    fs::remove_all(root_);
    fs::create_directories(root_);
    ok_ = sh("command -v openssl") == 0 &&
          sh(std::string(SINTONIA_PKI) + " " + (root_ / "good").string() + " add operator tuner recorder") == 0 &&
          sh(std::string(SINTONIA_PKI) + " " + (root_ / "other").string() + " add operator") == 0;
  }
  static void TearDownTestSuite() { fs::remove_all(root_); }
  void SetUp() override {
    if (!ok_) GTEST_SKIP() << "openssl is missing (deploy/setup.sh installs it): no PKI could be made";
    dir_ = root_ / ::testing::UnitTest::GetInstance()->current_test_info()->name();
    fs::copy(root_ / "good", dir_, fs::copy_options::recursive);
  }
  // The one-line reason check_security gives for operator's material in dir_.
  std::string reason(const std::string& identity = "operator") const {
    try {
      check_security(dir_.string(), identity);
    } catch (const TransportError& e) {
      return e.what();
    }
    return "";
  }
  std::string mine(const std::string& file) const { return (dir_ / "identities" / "operator" / file).string(); }

  static inline fs::path root_;
  static inline bool ok_ = false;
  fs::path dir_;
};

TEST_F(SecurityMaterial, TheScriptsMaterialPassesEveryCheck) {
  const auto f = check_security(dir_.string(), "operator");
  EXPECT_EQ(f.certificate, mine("cert.pem"));
  EXPECT_EQ(f.private_key, mine("key.pem"));
  EXPECT_EQ(f.permissions, mine("permissions.p7s"));
  EXPECT_EQ(f.governance, (dir_ / "governance.p7s").string());
  EXPECT_EQ(f.crl, (dir_ / "identity_ca.crl").string());
}

TEST_F(SecurityMaterial, AMissingFileIsNamed) {
  fs::remove(dir_ / "governance.p7s");
  EXPECT_EQ(reason(), "DDS Security: " + (dir_ / "governance.p7s").string() + ": missing (see deploy/security/README.md)");
  EXPECT_EQ(reason("nobody"), "DDS Security: " + (dir_ / "identities/nobody/cert.pem").string() +
                                  ": missing (see deploy/security/README.md)");
}

TEST_F(SecurityMaterial, AnExpiredCertificateIsRefused) {
  ASSERT_EQ(sh("cd " + (dir_ / "identities/operator").string() +
               " && openssl req -new -key key.pem -subj /C=PT/O=Sintonia/CN=operator -out c.csr"
               " && openssl x509 -req -in c.csr -CA ../../identity_ca.pem -CAkey ../../private/identity_ca.key"
               " -set_serial 4242 -days -1 -out cert.pem"),
            0);
  EXPECT_EQ(reason(), "DDS Security: " + mine("cert.pem") + ": certificate has expired");
}

TEST_F(SecurityMaterial, ACertificateOfAnotherCaIsRefused) {
  fs::copy_file(root_ / "other/identities/operator/cert.pem", mine("cert.pem"), fs::copy_options::overwrite_existing);
  fs::copy_file(root_ / "other/identities/operator/key.pem", mine("key.pem"), fs::copy_options::overwrite_existing);
  EXPECT_EQ(reason(), "DDS Security: " + mine("cert.pem") + ": not issued by the identity CA " +
                          (dir_ / "identity_ca.pem").string() + " (unable to get local issuer certificate)");
}

TEST_F(SecurityMaterial, PermissionsSignedByTheWrongCaAreRefused) {
  fs::copy_file(root_ / "other/identities/operator/permissions.p7s", mine("permissions.p7s"),
                fs::copy_options::overwrite_existing);
  const std::string r = reason();
  EXPECT_EQ(r.rfind("DDS Security: " + mine("permissions.p7s") + ": signature does not verify against the permissions CA " +
                        (dir_ / "permissions_ca.pem").string(), 0),
            0u)
      << r;
}

TEST_F(SecurityMaterial, ATamperedGovernanceIsRefused) {
  // An attacker with write access turns encryption off in the signed text.
  const fs::path g = dir_ / "governance.p7s";
  std::string text = slurp(g);
  const auto at = text.find("<data_protection_kind>ENCRYPT");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, std::string("<data_protection_kind>ENCRYPT").size(), "<data_protection_kind>NONE");
  std::ofstream(g, std::ios::trunc) << text;
  const std::string r = reason();
  EXPECT_EQ(r.rfind("DDS Security: " + g.string() + ": signature does not verify against the permissions CA", 0), 0u)
      << r;
}

TEST_F(SecurityMaterial, AKeyThatIsNotTheCertificatesIsRefused) {
  fs::copy_file(dir_ / "identities/tuner/key.pem", mine("key.pem"), fs::copy_options::overwrite_existing);
  EXPECT_EQ(reason(), "DDS Security: " + mine("key.pem") + ": is not the key of " + mine("cert.pem"));
}

TEST_F(SecurityMaterial, ARevokedCertificateIsRefused) {
  // Revoked by the script (which moves it aside), then put back as the holder would.
  ASSERT_EQ(sh(std::string(SINTONIA_PKI) + " " + dir_.string() + " revoke tuner"), 0);
  for (const auto& e : fs::directory_iterator(dir_ / "revoked")) fs::rename(e.path(), dir_ / "identities/tuner");
  EXPECT_EQ(reason("tuner"), "DDS Security: " + (dir_ / "identities/tuner/cert.pem").string() + ": certificate revoked");
}

// The daemons and the CLI refuse to start on bad material: one line naming the file, and the exit
// code each documents for a transport that cannot start (daemons 1, `sintonia gains` 2).
TEST_F(SecurityMaterial, DaemonsAndTheCliRefuseToStartNamingTheFile) {
  const fs::path g = dir_ / "governance.p7s";
  std::string text = slurp(g);
  text.replace(text.find("ENCRYPT"), 7, "NONE");
  std::ofstream(g, std::ios::trunc) << text;
  const std::string expected = "DDS Security: " + g.string() + ": signature does not verify against the permissions CA";
  struct Program {
    std::vector<std::string> argv;
    std::string prefix;
    int code;
  };
  const std::vector<Program> programs{
      {{SINTONIA_RECORDER_BIN, "--output", (dir_ / "rec").string()}, "sintonia-recorder: ", 1},
      {{SINTONIA_CLI_BIN, "gains", "--timeout", "1"}, "sintonia gains: ", 2},
  };
  for (const auto& p : programs) {
    for (const char* vendor : {"fast", "cyclone"}) {
      std::vector<std::string> argv = p.argv;
      for (const char* a : {"--vendor", vendor, "--domain", "231", "--security"}) argv.push_back(a);
      argv.push_back(dir_.string());
      sintonia::testing::ChildProcess child(argv);
      EXPECT_EQ(child.wait(20s), p.code) << p.argv[0] << " " << vendor << ": " << child.err();
      const std::string err = child.err();
      EXPECT_EQ(err.find(p.prefix + expected), 0u) << vendor << ": " << err;
      EXPECT_EQ(err.find('\n'), err.size() - 1) << "one line: " << err;
    }
  }
}

}  // namespace
