#include "sintonia/transport/security.h"

#include <openssl/err.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/x509.h>
#include <openssl/x509v3.h>
#include <openssl/x509_vfy.h>

#include <filesystem>
#include <memory>

#include "sintonia/transport/sender.h"
#include "sintonia/transport/transport.h"

namespace sintonia::transport {
namespace {

template <class T, void (*Free)(T*)>
struct Deleter {
  void operator()(T* p) const { Free(p); }
};
using Bio = std::unique_ptr<BIO, Deleter<BIO, BIO_free_all>>;
using Cert = std::unique_ptr<X509, Deleter<X509, X509_free>>;
using Key = std::unique_ptr<EVP_PKEY, Deleter<EVP_PKEY, EVP_PKEY_free>>;
using Store = std::unique_ptr<X509_STORE, Deleter<X509_STORE, X509_STORE_free>>;
using StoreCtx = std::unique_ptr<X509_STORE_CTX, Deleter<X509_STORE_CTX, X509_STORE_CTX_free>>;
using Pkcs7 = std::unique_ptr<PKCS7, Deleter<PKCS7, PKCS7_free>>;
using Crl = std::unique_ptr<X509_CRL, Deleter<X509_CRL, X509_CRL_free>>;

[[noreturn]] void fail(const std::string& file, const std::string& problem) {
  throw TransportError("DDS Security: " + file + ": " + problem);
}

std::string openssl_reason() {
  const unsigned long e = ERR_get_error();
  ERR_clear_error();
  if (e == 0) return "unknown OpenSSL error";
  char text[256];
  ERR_error_string_n(e, text, sizeof text);
  return text;
}

Bio open(const std::string& file) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec)) fail(file, "missing (see deploy/security/README.md)");
  Bio bio(BIO_new_file(file.c_str(), "r"));
  if (!bio) fail(file, "cannot be read");
  return bio;
}

Cert read_cert(const std::string& file) {
  Bio bio = open(file);
  Cert cert(PEM_read_bio_X509(bio.get(), nullptr, nullptr, nullptr));
  if (!cert) fail(file, "not a PEM certificate (" + openssl_reason() + ")");
  return cert;
}

// A store trusting `ca_file`, checking revocation against `crl_file` when given.
Store trust(const std::string& ca_file, const std::string& crl_file) {
  Store store(X509_STORE_new());
  Cert ca = read_cert(ca_file);
  X509_STORE_add_cert(store.get(), ca.get());
  X509_STORE_set_purpose(store.get(), X509_PURPOSE_ANY);
  if (!crl_file.empty()) {
    Bio bio = open(crl_file);
    Crl crl(PEM_read_bio_X509_CRL(bio.get(), nullptr, nullptr, nullptr));
    if (!crl) fail(crl_file, "not a PEM certificate revocation list (" + openssl_reason() + ")");
    X509_STORE_add_crl(store.get(), crl.get());
    X509_STORE_set_flags(store.get(), X509_V_FLAG_CRL_CHECK);
  }
  return store;
}

void check_certificate(const std::string& file, X509* cert, X509_STORE* store, const std::string& ca_file) {
  StoreCtx ctx(X509_STORE_CTX_new());
  X509_STORE_CTX_init(ctx.get(), store, cert, nullptr);
  if (X509_verify_cert(ctx.get()) == 1) return;
  const int err = X509_STORE_CTX_get_error(ctx.get());
  const std::string why = X509_verify_cert_error_string(err);
  if (err == X509_V_ERR_UNABLE_TO_GET_ISSUER_CERT_LOCALLY || err == X509_V_ERR_CERT_SIGNATURE_FAILURE ||
      err == X509_V_ERR_UNABLE_TO_GET_ISSUER_CERT) {
    fail(file, "not issued by the identity CA " + ca_file + " (" + why + ")");
  }
  fail(file, why);
}

void check_signed(const std::string& file, const std::string& ca_file) {
  Bio bio = open(file);
  BIO* content = nullptr;
  Pkcs7 p7(SMIME_read_PKCS7(bio.get(), &content));
  Bio content_owner(content);
  if (!p7) fail(file, "not an S/MIME signed document (" + openssl_reason() + ")");
  Store store = trust(ca_file, "");
  Bio out(BIO_new(BIO_s_mem()));
  if (PKCS7_verify(p7.get(), nullptr, store.get(), content, out.get(), 0) != 1) {
    fail(file, "signature does not verify against the permissions CA " + ca_file + " (" + openssl_reason() + ")");
  }
}

}  // namespace

SecurityFiles check_security(const std::string& dir, const std::string& identity) {
  if (dir.empty()) throw TransportError("DDS Security: no security directory given");
  if (!valid_identity(identity)) {
    throw TransportError("DDS Security: identity '" + identity +
                         "' is not a name of the form ROLE or ROLE-INSTANCE (lowercase letters, digits, '-')");
  }
  const std::filesystem::path d(dir);
  const std::filesystem::path mine = d / "identities" / identity;
  SecurityFiles f;
  f.identity_ca = (d / "identity_ca.pem").string();
  f.permissions_ca = (d / "permissions_ca.pem").string();
  f.governance = (d / "governance.p7s").string();
  f.certificate = (mine / "cert.pem").string();
  f.private_key = (mine / "key.pem").string();
  f.permissions = (mine / "permissions.p7s").string();
  std::error_code ec;
  if (std::filesystem::exists(d / "identity_ca.crl", ec)) f.crl = (d / "identity_ca.crl").string();

  Store identities = trust(f.identity_ca, f.crl);
  Cert cert = read_cert(f.certificate);
  check_certificate(f.certificate, cert.get(), identities.get(), f.identity_ca);
  {
    Bio bio = open(f.private_key);
    Key key(PEM_read_bio_PrivateKey(bio.get(), nullptr, nullptr, nullptr));
    if (!key) fail(f.private_key, "not a PEM private key (" + openssl_reason() + ")");
    if (X509_check_private_key(cert.get(), key.get()) != 1) {
      ERR_clear_error();
      fail(f.private_key, "is not the key of " + f.certificate);
    }
  }
  check_signed(f.governance, f.permissions_ca);
  check_signed(f.permissions, f.permissions_ca);
  return f;
}

}  // namespace sintonia::transport
