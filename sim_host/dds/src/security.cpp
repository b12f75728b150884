#include "funnelfc/dds/security.hpp"

#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/x509.h>
#include <openssl/x509_vfy.h>

#include <memory>
#include <stdexcept>
#include <system_error>

namespace funnelfc::dds {
namespace {

namespace fs = std::filesystem;

template <auto Free>
struct Deleter {
  template <class T>
  void operator()(T* p) const {
    Free(p);
  }
};
using Bio = std::unique_ptr<BIO, Deleter<BIO_free_all>>;
using Cert = std::unique_ptr<X509, Deleter<X509_free>>;
using Key = std::unique_ptr<EVP_PKEY, Deleter<EVP_PKEY_free>>;
using Store = std::unique_ptr<X509_STORE, Deleter<X509_STORE_free>>;
using StoreCtx = std::unique_ptr<X509_STORE_CTX, Deleter<X509_STORE_CTX_free>>;
using Pkcs7 = std::unique_ptr<PKCS7, Deleter<PKCS7_free>>;

[[noreturn]] void refuse(const fs::path& file, const std::string& what) {
  ERR_clear_error();
  throw SecurityError("--dds-security: " + file.string() + ": " + what);
}

Bio openFile(const fs::path& file) {
  Bio bio(BIO_new_file(file.c_str(), "rb"));
  if (!bio) {
    refuse(file, "cannot be read (expected an enclave of tools/dds_security_setup.sh)");
  }
  return bio;
}

Cert readCertificate(const fs::path& file) {
  Bio bio = openFile(file);
  Cert cert(PEM_read_bio_X509(bio.get(), nullptr, nullptr, nullptr));
  if (!cert) {
    refuse(file, "not a PEM certificate");
  }
  return cert;
}

/// What memory BIO @p mem holds.
std::string textOf(BIO* mem) {
  char* data = nullptr;
  const long n = BIO_get_mem_data(mem, &data);
  return n > 0 ? std::string(data, static_cast<std::size_t>(n)) : std::string();
}

std::string asText(const ASN1_TIME* t) {
  Bio mem(BIO_new(BIO_s_mem()));
  ASN1_TIME_print(mem.get(), t);
  const std::string text = textOf(mem.get());
  return text.empty() ? std::string("?") : text;
}

std::string subjectOf(const X509* cert) {
  Bio mem(BIO_new(BIO_s_mem()));
  X509_NAME_print_ex(mem.get(), X509_get_subject_name(cert), 0, XN_FLAG_RFC2253);
  return textOf(mem.get());
}

/// A store that trusts @p ca alone.
Store trusting(X509* ca) {
  Store store(X509_STORE_new());
  X509_STORE_add_cert(store.get(), ca);  // the store takes its own reference
  return store;
}

void checkIdentity(const fs::path& cert_file, X509* cert, const fs::path& ca_file, X509* ca, std::time_t now) {
  const Store store = trusting(ca);
  const StoreCtx ctx(X509_STORE_CTX_new());
  X509_STORE_CTX_init(ctx.get(), store.get(), cert, nullptr);
  X509_STORE_CTX_set_time(ctx.get(), 0, now);
  if (X509_verify_cert(ctx.get()) == 1) {
    return;
  }
  const int error = X509_STORE_CTX_get_error(ctx.get());
  if (error == X509_V_ERR_CERT_HAS_EXPIRED) {
    refuse(cert_file, "the certificate expired on " + asText(X509_get0_notAfter(cert)) +
                          " (expected a valid one: enrol this participant again)");
  }
  if (error == X509_V_ERR_CERT_NOT_YET_VALID) {
    refuse(cert_file,
           "the certificate is valid only from " + asText(X509_get0_notBefore(cert)) + " (is the clock right?)");
  }
  refuse(cert_file, std::string("not a certificate of ") + ca_file.filename().string() + " (" +
                        X509_verify_cert_error_string(error) + ")");
}

/// The text of S/MIME document @p file once its signature by @p ca is verified.
std::string verifiedDocument(const fs::path& file, const fs::path& ca_file, X509* ca, std::time_t now) {
  Bio in = openFile(file);
  BIO* content_raw = nullptr;
  Pkcs7 p7(SMIME_read_PKCS7(in.get(), &content_raw));
  const Bio content(content_raw);
  if (!p7) {
    refuse(file, "not an S/MIME signed document (expected openssl smime -sign -text by the permissions CA)");
  }
  const Store store = trusting(ca);
  X509_VERIFY_PARAM* param = X509_STORE_get0_param(store.get());
  X509_VERIFY_PARAM_set_time(param, now);
  Bio out(BIO_new(BIO_s_mem()));
  if (PKCS7_verify(p7.get(), nullptr, store.get(), content.get(), out.get(), PKCS7_TEXT) != 1) {
    refuse(file, "its signature does not verify against " + ca_file.filename().string() +
                     " (expected the document as signed by the permissions CA, with -text, unchanged)");
  }
  return textOf(out.get());
}

std::string fileUri(const fs::path& file) { return "file://" + file.string(); }

}  // namespace

SecurityMaterial loadSecurityMaterial(const fs::path& dir, std::time_t now) {
  std::error_code ec;
  const fs::path abs = fs::absolute(dir, ec);
  if (ec || !fs::is_directory(abs, ec)) {
    throw SecurityError("--dds-security: value \"" + dir.string() +
                        "\" is not allowed (expected an enclave folder of tools/dds_security_setup.sh)");
  }
  for (const char* name : kEnclaveFiles) {
    if (!fs::is_regular_file(abs / name, ec)) {
      refuse(abs / name, "missing (expected an enclave of tools/dds_security_setup.sh)");
    }
  }
  const fs::path identity_ca_file = abs / "identity_ca.cert.pem";
  const fs::path cert_file = abs / "cert.pem";
  const fs::path key_file = abs / "key.pem";
  const fs::path permissions_ca_file = abs / "permissions_ca.cert.pem";
  const Cert identity_ca = readCertificate(identity_ca_file);
  const Cert cert = readCertificate(cert_file);
  checkIdentity(cert_file, cert.get(), identity_ca_file, identity_ca.get(), now);
  {
    Bio bio = openFile(key_file);
    const Key key(PEM_read_bio_PrivateKey(bio.get(), nullptr, nullptr, nullptr));
    if (!key) {
      refuse(key_file, "not a PEM private key without a password");
    }
    if (X509_check_private_key(cert.get(), key.get()) != 1) {
      refuse(key_file, "not the key of cert.pem (expected the key the certificate was issued for)");
    }
  }
  const Cert permissions_ca = readCertificate(permissions_ca_file);
  const std::string governance =
      verifiedDocument(abs / "governance.p7s", permissions_ca_file, permissions_ca.get(), now);
  if (governance.find("<domain_access_rules>") == std::string::npos) {
    refuse(abs / "governance.p7s", "signed, but not a governance document (no <domain_access_rules>)");
  }
  const std::string permissions =
      verifiedDocument(abs / "permissions.p7s", permissions_ca_file, permissions_ca.get(), now);
  SecurityMaterial m;
  m.dir = abs;
  m.subject = subjectOf(cert.get());
  if (permissions.find("<subject_name>" + m.subject + "</subject_name>") == std::string::npos) {
    refuse(abs / "permissions.p7s", "no grant for this identity's subject \"" + m.subject + "\"");
  }
  {
    std::tm tm{};
    if (ASN1_TIME_to_tm(X509_get0_notAfter(cert.get()), &tm) == 1) {
      m.not_after = timegm(&tm);
    }
  }
  const std::string auth = "dds.sec.auth.builtin.PKI-DH.";
  const std::string access = "dds.sec.access.builtin.Access-Permissions.";
  m.properties = {{"dds.sec.auth.plugin", "builtin.PKI-DH"},
                  {auth + "identity_ca", fileUri(identity_ca_file)},
                  {auth + "identity_certificate", fileUri(cert_file)},
                  {auth + "private_key", fileUri(key_file)},
                  {"dds.sec.access.plugin", "builtin.Access-Permissions"},
                  {access + "permissions_ca", fileUri(permissions_ca_file)},
                  {access + "governance", fileUri(abs / "governance.p7s")},
                  {access + "permissions", fileUri(abs / "permissions.p7s")},
                  {"dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC"}};
  return m;
}

}  // namespace funnelfc::dds
