// DDS Security material (funnelfc::dds::loadSecurityMaterial) on enclaves made by tools/dds_security_setup.sh: the
// good ones give the plugins' properties; every kind of bad material (a missing file, a certificate of another CA
// or expired, a key of another certificate, an unsigned, a touched or a wrongly signed document, no grant for the
// identity) is one line naming the file.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <map>
#include <stdexcept>
#include <string>

#include "../sim/scenario_files.hpp"
#include "funnelfc/dds/security.hpp"

namespace funnelfc::test {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

/// The set-up's output, made once for the suite.
class SecurityMaterial : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();  // NOLINT(cppcoreguidelines-owning-memory): the suite's, freed in TearDownTestSuite
    const std::string cmd = "bash " + (kSourceDir / "tools/dds_security_setup.sh").string() + " " +
                            (dir_->path() / "sec").string() + " > /dev/null";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  }
  static void TearDownTestSuite() {
    delete dir_;  // NOLINT(cppcoreguidelines-owning-memory)
    dir_ = nullptr;
  }

  static fs::path enclave(const std::string& name) { return dir_->path() / "sec/enclaves" / name; }
  static fs::path ca() { return dir_->path() / "sec/ca"; }

  /// A copy of enclave @p name to change, named @p copy.
  static fs::path copyOf(const std::string& name, const std::string& copy) {
    const fs::path to = dir_->path() / copy;
    fs::remove_all(to);
    fs::copy(enclave(name), to);
    return to;
  }

  static std::string refusal(const fs::path& dir) {
    try {
      (void)dds::loadSecurityMaterial(dir);
    } catch (const std::runtime_error& e) {
      const std::string what = e.what();
      EXPECT_EQ(what.find('\n'), std::string::npos) << what;
      return what;
    }
    ADD_FAILURE() << dir << " was accepted";
    return {};
  }

  static TempDir* dir_;
};

TempDir* SecurityMaterial::dir_ = nullptr;

TEST_F(SecurityMaterial, AGoodEnclaveGivesTheThreePluginsOnItsFiles) {
  for (const char* name : {"vehicle", "ground", "observer", "stranger"}) {
    const dds::SecurityMaterial m = dds::loadSecurityMaterial(enclave(name));
    EXPECT_EQ(m.subject, "CN=funnelfc-" + std::string(name) + ",O=funnelfc");
    EXPECT_TRUE(m.dir.is_absolute());
    std::map<std::string, std::string> p(m.properties.begin(), m.properties.end());
    EXPECT_EQ(p.size(), m.properties.size()) << "each property once";
    EXPECT_EQ(p["dds.sec.auth.plugin"], "builtin.PKI-DH");
    EXPECT_EQ(p["dds.sec.access.plugin"], "builtin.Access-Permissions");
    EXPECT_EQ(p["dds.sec.crypto.plugin"], "builtin.AES-GCM-GMAC");
    EXPECT_EQ(p["dds.sec.auth.builtin.PKI-DH.identity_certificate"], "file://" + (m.dir / "cert.pem").string());
    EXPECT_EQ(p["dds.sec.auth.builtin.PKI-DH.private_key"], "file://" + (m.dir / "key.pem").string());
    EXPECT_EQ(p["dds.sec.access.builtin.Access-Permissions.permissions"],
              "file://" + (m.dir / "permissions.p7s").string());
    EXPECT_GT(m.not_after, std::time(nullptr));
  }
}

TEST_F(SecurityMaterial, AMissingFileOrFolderIsNamed) {
  for (const char* file : dds::kEnclaveFiles) {
    const fs::path d = copyOf("vehicle", "missing");
    fs::remove(d / file);
    const std::string why = refusal(d);
    EXPECT_THAT(why, HasSubstr((d / file).string() + ": missing")) << file;
  }
  EXPECT_THAT(refusal(dir_->path() / "nowhere"), HasSubstr("--dds-security: value"));
}

TEST_F(SecurityMaterial, AnExpiredCertificateSaysWhen) {
  const std::string why = refusal(enclave("expired"));
  EXPECT_THAT(why, HasSubstr("cert.pem: the certificate expired on"));
}

TEST_F(SecurityMaterial, ACertificateIsCheckedAtTheGivenTime) {
  const std::time_t long_ago = 0;  // 1970: before any certificate made today
  try {
    (void)dds::loadSecurityMaterial(enclave("vehicle"), long_ago);
    ADD_FAILURE() << "accepted in 1970";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("cert.pem: the certificate is valid only from"));
  }
}

TEST_F(SecurityMaterial, ACertificateOfAnotherCaIsRefused) {
  const fs::path d = copyOf("vehicle", "foreign_cert");
  fs::copy_file(enclave("stranger") / "cert.pem", d / "cert.pem", fs::copy_options::overwrite_existing);
  fs::copy_file(enclave("stranger") / "key.pem", d / "key.pem", fs::copy_options::overwrite_existing);
  EXPECT_THAT(refusal(d), HasSubstr("cert.pem: not a certificate of identity_ca.cert.pem"));
}

TEST_F(SecurityMaterial, AKeyThatIsNotTheCertificatesIsRefused) {
  const fs::path d = copyOf("vehicle", "other_key");
  fs::copy_file(enclave("ground") / "key.pem", d / "key.pem", fs::copy_options::overwrite_existing);
  EXPECT_THAT(refusal(d), HasSubstr("key.pem: not the key of cert.pem"));
  writeText(d / "key.pem", "-----BEGIN PRIVATE KEY-----\nbm90IGEga2V5\n-----END PRIVATE KEY-----\n");
  EXPECT_THAT(refusal(d), HasSubstr("key.pem: not a PEM private key"));
}

TEST_F(SecurityMaterial, AnUnsignedATouchedOrAWronglySignedDocumentIsRefused) {
  {
    const fs::path d = copyOf("vehicle", "unsigned");
    fs::copy_file(dir_->path() / "sec/governance.xml", d / "governance.p7s", fs::copy_options::overwrite_existing);
    EXPECT_THAT(refusal(d), HasSubstr("governance.p7s: not an S/MIME signed document"));
  }
  {
    const fs::path d = copyOf("vehicle", "touched");
    std::string text = readText(d / "permissions.p7s");
    const std::size_t at = text.find("<default>DENY</default>");
    ASSERT_NE(at, std::string::npos);
    text.replace(at, 23, "<default>ALLOW</default>");
    writeText(d / "permissions.p7s", text);
    EXPECT_THAT(refusal(d), HasSubstr("permissions.p7s: its signature does not verify against "
                                      "permissions_ca.cert.pem"));
  }
  {
    const fs::path d = copyOf("vehicle", "wrongly_signed");
    fs::copy_file(enclave("stranger") / "permissions.p7s", d / "permissions.p7s", fs::copy_options::overwrite_existing);
    EXPECT_THAT(refusal(d), HasSubstr("permissions.p7s: its signature does not verify"));
  }
  {
    const fs::path d = copyOf("vehicle", "corrupt_ca");
    writeText(d / "permissions_ca.cert.pem", "not a certificate\n");
    EXPECT_THAT(refusal(d), HasSubstr("permissions_ca.cert.pem: not a PEM certificate"));
  }
}

TEST_F(SecurityMaterial, PermissionsWithoutAGrantForTheIdentityAreRefused) {
  const fs::path d = copyOf("vehicle", "no_grant");
  const fs::path xml = dir_->path() / "nobody.xml";
  writeText(xml,
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<dds><permissions><grant name=\"nobody\">"
            "<subject_name>CN=nobody,O=funnelfc</subject_name></grant></permissions></dds>\n");
  const std::string cmd = "openssl smime -sign -text -in " + xml.string() + " -out " +
                          (d / "permissions.p7s").string() + " -signer " + (ca() / "ca.pem").string() + " -inkey " +
                          (ca() / "ca.key").string();
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  EXPECT_THAT(refusal(d), HasSubstr("permissions.p7s: no grant for this identity's subject "
                                    "\"CN=funnelfc-vehicle,O=funnelfc\""));
}

}  // namespace
}  // namespace funnelfc::test
