// A backend that cannot start fails at once with a message naming the file or setting.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <string>

#include "domain.h"
#include "sintonia/transport/flags.h"
#include "sintonia/transport/typed.h"

namespace sintonia::transport {
namespace {

class TempFile {
 public:
  explicit TempFile(const std::string& text) {
    char tmpl[] = "/tmp/sintonia-config-XXXXXX.xml";
    const int fd = mkstemps(tmpl, 4);
    close(fd);
    path_ = tmpl;
    std::ofstream(path_) << text;
  }
  ~TempFile() { std::remove(path_.c_str()); }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

std::string start_error_of(const Config& c) {
  try {
    make_transport(c);
  } catch (const TransportError& e) {
    return e.what();
  }
  return "";
}

std::string start_error(Backend backend, int domain, const std::string& vendor_config) {
  Config c;
  c.backend = backend;
  c.domain_id = domain;
  c.vendor_config = vendor_config;
  c.insecure = true;
  try {
    make_transport(c);
  } catch (const TransportError& e) {
    return e.what();
  }
  return "";
}

TEST(TransportErrors, MalformedFastProfileNamesTheFile) {
  testing::DomainLease lease;
  TempFile bad("<dds><profiles><participant profile_name=\"sintonia\"><rtps>");
  const std::string msg = start_error(Backend::kFast, lease.id(), bad.path());
  EXPECT_NE(msg.find(bad.path()), std::string::npos) << msg;
  EXPECT_NE(msg.find("malformed"), std::string::npos) << msg;
}

TEST(TransportErrors, FastProfileWithoutSintoniaParticipantIsRejected) {
  testing::DomainLease lease;
  TempFile other(R"(<?xml version="1.0"?><dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">)"
                 R"(<profiles><participant profile_name="other_only"><rtps/></participant></profiles></dds>)");
  const std::string msg = start_error(Backend::kFast, lease.id(), other.path());
  EXPECT_NE(msg.find("no participant profile named 'sintonia'"), std::string::npos) << msg;
  EXPECT_NE(msg.find(other.path()), std::string::npos) << msg;
}

TEST(TransportErrors, MissingFastProfileNamesTheFile) {
  testing::DomainLease lease;
  const std::string msg = start_error(Backend::kFast, lease.id(), "/nonexistent/profile.xml");
  EXPECT_NE(msg.find("/nonexistent/profile.xml"), std::string::npos) << msg;
}

TEST(TransportErrors, MalformedCycloneConfigNamesTheFile) {
  testing::DomainLease lease;
  TempFile bad("<CycloneDDS><Domain><General><NoSuchElement>1</NoSuchElement></General></Domain></CycloneDDS>");
  const std::string msg = start_error(Backend::kCyclone, lease.id(), bad.path());
  EXPECT_NE(msg.find(bad.path()), std::string::npos) << msg;
  EXPECT_NE(msg.find("rejected"), std::string::npos) << msg;
}

TEST(TransportErrors, MissingCycloneConfigNamesTheFile) {
  testing::DomainLease lease;
  const std::string msg = start_error(Backend::kCyclone, lease.id(), "/nonexistent/cyclone.xml");
  EXPECT_NE(msg.find("cannot read configuration file '/nonexistent/cyclone.xml'"), std::string::npos) << msg;
}

TEST(TransportErrors, DomainIdOutOfRangeIsRejectedOnEveryBackend) {
  for (Backend b : {Backend::kFast, Backend::kCyclone, Backend::kInproc}) {
    EXPECT_EQ(start_error(b, 233, ""), "domain id must be in 0..232 (got 233)") << to_string(b);
    EXPECT_EQ(start_error(b, -1, ""), "domain id must be in 0..232 (got -1)") << to_string(b);
  }
}

// Secure by default: a DDS backend starts only with security material or an explicit --insecure.
TEST(TransportErrors, DdsNeedsSecurityOrAnExplicitInsecure) {
  for (Backend b : {Backend::kFast, Backend::kCyclone}) {
    Config c;
    c.backend = b;
    EXPECT_EQ(start_error_of(c),
              "no DDS Security material: give --security DIR (made by deploy/security/sintonia-pki), or --insecure to "
              "run without authentication, access control or encryption")
        << to_string(b);
    c.insecure = true;
    c.security_dir = "/etc/sintonia/security";
    EXPECT_EQ(start_error_of(c), "--security and --insecure exclude each other") << to_string(b);
    c.insecure = false;
    c.security_dir = "/nonexistent/security";
    EXPECT_EQ(start_error_of(c),
              "DDS Security: /nonexistent/security/identity_ca.pem: missing (see deploy/security/README.md)")
        << to_string(b);
  }
  Config c;
  c.backend = Backend::kInproc;  // the unit tests' bus: no network, nothing to secure
  EXPECT_EQ(start_error_of(c), "");
  c.identity = "op.alice";
  EXPECT_EQ(start_error_of(c),
            "identity 'op.alice' must be ROLE or ROLE-INSTANCE: lowercase letters and digits joined by '-', at most "
            "64 characters");
}

TEST(TransportErrors, TypeMismatchOnATopicIsRejectedOnEveryBackend) {
  testing::DomainLease lease;
  for (Backend b : {Backend::kFast, Backend::kCyclone, Backend::kInproc}) {
    Config c;
    c.backend = b;
    c.domain_id = lease.id();
    c.insecure = true;
    auto t = make_transport(c);
    Writer<wire::GainState> first(*t, topic<wire::GainState>("errors/gains", QosClass::kState));
    try {
      Reader<wire::LoopSample> wrong(*t, topic<wire::LoopSample>("errors/gains", QosClass::kState));
      ADD_FAILURE() << "no error on " << to_string(b);
    } catch (const TransportError& e) {
      EXPECT_STREQ(e.what(), "type mismatch on topic 'errors/gains': it carries sintonia::GainState, not sintonia::LoopSample");
    }
  }
}

TEST(TransportFlags, ParsesAndRemovesTransportFlags) {
  std::vector<std::string> args{"run", "--vendor", "cyclone", "--domain", "42", "--partition", "p1", "--dds-config", "x.xml", "--other"};
  const Config c = parse_transport_flags(args);
  EXPECT_EQ(c.backend, Backend::kCyclone);
  EXPECT_EQ(c.domain_id, 42);
  EXPECT_EQ(c.partition, "p1");
  EXPECT_EQ(c.vendor_config, "x.xml");
  EXPECT_EQ(args, (std::vector<std::string>{"run", "--other"}));
}

TEST(TransportFlags, RejectsBadValuesNamingTheFlag) {
  auto error = [](std::vector<std::string> args) {
    try {
      parse_transport_flags(args);
    } catch (const TransportError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(error({"--domain", "300"}), "--domain must be an integer in 0..232 (got '300')");
  EXPECT_EQ(error({"--domain", "7x"}), "--domain must be an integer in 0..232 (got '7x')");
  EXPECT_EQ(error({"--vendor", "opendds"}), "vendor must be one of fast, cyclone, inproc (got 'opendds')");
  EXPECT_EQ(error({"--partition"}), "--partition needs a value");
}

}  // namespace
}  // namespace sintonia::transport
