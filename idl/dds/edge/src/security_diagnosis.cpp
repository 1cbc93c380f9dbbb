// Why Fast DDS refused a secure participant, in words: Fast DDS 2.9.1 logs some of its local
// security checks only as "Cannot create participant due to initialization error" (a tampered
// governance file, for one). The same checks its builtin plugins make, with OpenSSL.
#include <openssl/err.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/x509.h>
#include <openssl/x509_vfy.h>

#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "convoy/dds/participant.hpp"

namespace convoy::dds {

namespace {

namespace fs = std::filesystem;

template <typename T, void (*Free)(T*)>
struct Deleter {
  void operator()(T* p) const { Free(p); }
};
using X509Ptr = std::unique_ptr<X509, Deleter<X509, X509_free>>;
using StorePtr = std::unique_ptr<X509_STORE, Deleter<X509_STORE, X509_STORE_free>>;
using StoreContextPtr =
    std::unique_ptr<X509_STORE_CTX, Deleter<X509_STORE_CTX, X509_STORE_CTX_free>>;
using KeyPtr = std::unique_ptr<EVP_PKEY, Deleter<EVP_PKEY, EVP_PKEY_free>>;
using Pkcs7Ptr = std::unique_ptr<PKCS7, Deleter<PKCS7, PKCS7_free>>;
using BioPtr = std::unique_ptr<BIO, Deleter<BIO, BIO_free_all>>;

std::string OpenSslError() {
  const unsigned long code = ERR_get_error();
  ERR_clear_error();
  if (code == 0) return "unknown OpenSSL error";
  char text[256];
  ERR_error_string_n(code, text, sizeof text);
  return text;
}

X509Ptr ReadCertificate(const fs::path& file, std::string& problem) {
  std::unique_ptr<FILE, int (*)(FILE*)> in(std::fopen(file.c_str(), "r"), &std::fclose);
  if (!in) {
    problem = file.string() + ": cannot be opened";
    return nullptr;
  }
  X509Ptr certificate(PEM_read_X509(in.get(), nullptr, nullptr, nullptr));
  if (!certificate) problem = file.string() + ": not a PEM certificate (" + OpenSslError() + ")";
  return certificate;
}

// A store that trusts exactly `ca_file`.
StorePtr TrustOnly(const fs::path& ca_file, std::string& problem) {
  X509Ptr ca = ReadCertificate(ca_file, problem);
  if (!ca) return nullptr;
  StorePtr store(X509_STORE_new());
  if (!store || X509_STORE_add_cert(store.get(), ca.get()) != 1) {
    problem = ca_file.string() + ": " + OpenSslError();
    return nullptr;
  }
  return store;
}

// The identity certificate is issued by the identity CA, valid now, and matches the key.
std::string CheckIdentity(const fs::path& store_dir, const fs::path& identity_dir) {
  std::string problem;
  const fs::path ca_file = store_dir / "identity_ca.pem";
  const fs::path cert_file = identity_dir / "cert.pem";
  StorePtr trust = TrustOnly(ca_file, problem);
  if (!trust) return problem;
  X509Ptr certificate = ReadCertificate(cert_file, problem);
  if (!certificate) return problem;
  StoreContextPtr context(X509_STORE_CTX_new());
  if (!context ||
      X509_STORE_CTX_init(context.get(), trust.get(), certificate.get(), nullptr) != 1) {
    return cert_file.string() + ": " + OpenSslError();
  }
  if (X509_verify_cert(context.get()) != 1) {
    return cert_file.string() + " is not valid for the identity CA " + ca_file.string() + ": " +
           X509_verify_cert_error_string(X509_STORE_CTX_get_error(context.get()));
  }
  const fs::path key_file = identity_dir / "key.pem";
  std::unique_ptr<FILE, int (*)(FILE*)> in(std::fopen(key_file.c_str(), "r"), &std::fclose);
  if (!in) return key_file.string() + ": cannot be opened";
  KeyPtr key(PEM_read_PrivateKey(in.get(), nullptr, nullptr, nullptr));
  if (!key) return key_file.string() + ": not a PEM private key (" + OpenSslError() + ")";
  if (X509_check_private_key(certificate.get(), key.get()) != 1) {
    return key_file.string() + " is not the key of " + cert_file.string();
  }
  return {};
}

// `document` (S/MIME, as `openssl smime -sign -text` writes it) is signed by the permissions CA.
std::string CheckSignedBy(const fs::path& document, const fs::path& ca_file) {
  std::string problem;
  StorePtr trust = TrustOnly(ca_file, problem);
  if (!trust) return problem;
  BioPtr in(BIO_new_file(document.c_str(), "r"));
  if (!in) return document.string() + ": cannot be opened";
  BIO* content_raw = nullptr;
  Pkcs7Ptr signature(SMIME_read_PKCS7(in.get(), &content_raw));
  BioPtr content(content_raw);
  if (!signature)
    return document.string() + ": not an S/MIME signed document (" + OpenSslError() + ")";
  BioPtr out(BIO_new(BIO_s_mem()));
  if (PKCS7_verify(signature.get(), nullptr, trust.get(), content.get(), out.get(), PKCS7_TEXT) !=
      1) {
    return document.string() + ": its signature does not verify against the permissions CA " +
           ca_file.string() +
           " (tampered, or signed by another CA such as the identity CA): " + OpenSslError();
  }
  return {};
}

}  // namespace

std::string DiagnoseSecureParticipant(const std::string& keystore, const std::string& name) {
  const fs::path store_dir = fs::absolute(keystore);
  const fs::path identity_dir = store_dir / "participants" / name;
  if (std::string problem = CheckIdentity(store_dir, identity_dir); !problem.empty()) {
    return problem;
  }
  const fs::path permissions_ca = store_dir / "permissions_ca.pem";
  if (std::string problem = CheckSignedBy(store_dir / "governance.p7s", permissions_ca);
      !problem.empty()) {
    return problem;
  }
  return CheckSignedBy(identity_dir / "permissions.p7s", permissions_ca);
}

}  // namespace convoy::dds
