#include "funnelfc/dds/topics.hpp"

namespace funnelfc::dds {
namespace {

constexpr std::size_t kMaxNamespaceChars = 64;

bool isTokenStart(char c) { return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || c == '_'; }
bool isTokenChar(char c) { return isTokenStart(c) || (c >= '0' && c <= '9'); }

std::string topic(std::string_view ns, const char* leaf) {
  std::string t = "rt/";
  t.append(ns).append("/").append(leaf);
  return t;
}

}  // namespace

std::string telemetryTopic(std::string_view ns) { return topic(ns, "telemetry"); }
std::string statusTopic(std::string_view ns) { return topic(ns, "status"); }
std::string commandTopic(std::string_view ns) { return topic(ns, "command"); }

std::optional<std::string> namespaceError(std::string_view ns) {
  bool ok = !ns.empty() && ns.size() <= kMaxNamespaceChars && ns.find("__") == std::string_view::npos;
  bool token_start = true;
  for (const char c : ns) {
    if (!ok) {
      break;
    }
    if (c == '/') {
      ok = !token_start;  // no empty token
      token_start = true;
    } else {
      ok = token_start ? isTokenStart(c) : isTokenChar(c);
      token_start = false;
    }
  }
  if (ok && !token_start) {
    return std::nullopt;
  }
  std::string shown;
  for (const char c : ns) {
    const auto u = static_cast<unsigned char>(c);
    shown += (u < 0x20U || u == 0x7FU) ? '?' : c;
  }
  return "namespace: value \"" + shown +
         "\" is not allowed (expected ROS 2 name tokens [A-Za-z_][A-Za-z0-9_]* joined by '/', without \"__\", at "
         "most 64 characters)";
}

std::optional<std::string> domainError(std::int64_t domain_id) {
  if (domain_id >= 0 && domain_id <= static_cast<std::int64_t>(kMaxDomainId)) {
    return std::nullopt;
  }
  return "domain: value " + std::to_string(domain_id) + " is not allowed (expected an integer in [0, " +
         std::to_string(kMaxDomainId) + "])";
}

}  // namespace funnelfc::dds
