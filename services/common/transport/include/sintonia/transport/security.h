#pragma once
// The DDS Security material of one identity, as deploy/security/sintonia-pki lays it out in DIR:
//   identity_ca.pem, permissions_ca.pem, governance.p7s, identity_ca.crl (optional)
//   identities/NAME/cert.pem, key.pem, permissions.p7s
// The backends hand these files to the vendors' standard plugins (PKI-DH authentication, builtin
// access control, AES-GCM-GMAC). They are checked first, so that a daemon refuses to start with a
// one-line reason naming the file instead of a vendor's log or, on Fast DDS, silence.
#include <string>

namespace sintonia::transport {

struct SecurityFiles {
  std::string identity_ca;
  std::string permissions_ca;
  std::string governance;
  std::string certificate;
  std::string private_key;
  std::string permissions;
  std::string crl;  // empty when DIR has no identity_ca.crl
};

// Checks DIR's files for `identity` and returns their paths. Throws TransportError naming the file
// when one is missing or unreadable; a certificate is not PEM, expired, not yet valid, revoked, or
// not issued by identity_ca.pem; the key is not the certificate's; governance.p7s or
// permissions.p7s is altered or not signed by permissions_ca.pem.
SecurityFiles check_security(const std::string& dir, const std::string& identity);

}  // namespace sintonia::transport
