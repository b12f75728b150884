#pragma once
/// @file
/// DDS Security material of one participant: an enclave folder with a ROS 2 (SROS 2) enclave's file names, as
/// tools/dds_security_setup.sh makes them, checked with OpenSSL before Fast DDS sees it (Fast DDS 2.9 refuses bad
/// material without saying which file or why), and the participant properties of the builtin plugins
/// (PKI-DH authentication, Access-Permissions, AES-GCM-GMAC) that load it.

#include <array>
#include <ctime>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace funnelfc::dds {

/// Security material refused, or an endpoint the permissions do not allow: one line naming the file or the topic.
/// The tools exit 2 on it (bad input), not 1 (a DDS failure).
class SecurityError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The files of an enclave.
inline constexpr std::array<const char*, 6> kEnclaveFiles = {
    "identity_ca.cert.pem", "cert.pem", "key.pem", "permissions_ca.cert.pem", "governance.p7s", "permissions.p7s"};

/// An enclave that passed every check.
struct SecurityMaterial {
  std::filesystem::path dir;  ///< absolute
  std::string subject;        ///< the identity certificate's subject, RFC 2253 (as the permissions name it)
  std::time_t not_after = 0;  ///< when the identity certificate expires
  /// Fast DDS participant properties (name, value) that enable the three builtin plugins on these files.
  std::vector<std::pair<std::string, std::string>> properties;
};

/// Checks enclave @p dir at time @p now: every file present; the identity certificate issued by the identity CA
/// and valid at @p now; the key the certificate's; governance and permissions S/MIME documents signed by the
/// permissions CA; a grant in the permissions for the certificate's subject. Throws SecurityError with one line
/// naming the file, what is wrong and what is expected.
[[nodiscard]] SecurityMaterial loadSecurityMaterial(const std::filesystem::path& dir,
                                                    std::time_t now = std::time(nullptr));

}  // namespace funnelfc::dds
