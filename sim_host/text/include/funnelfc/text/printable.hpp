#pragma once
/// @file
/// Text for one-line messages, shared by the host libraries (configuration, run, flight log, replay, DDS commands).

#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>

namespace funnelfc::text {

/// @p text with control characters escaped (\n, \t, \r, \xHH), so that it fits in a one-line message.
inline std::string printable(std::string_view text) {
  std::string out;
  for (const char c : text) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '\n') {
      out += "\\n";
    } else if (c == '\t') {
      out += "\\t";
    } else if (c == '\r') {
      out += "\\r";
    } else if (u < 0x20U || u == 0x7FU) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02X", u);
      out += buf;
    } else {
      out += c;
    }
  }
  return out;
}

/// @p v as "0x" and at least @p digits hexadecimal digits: hex(0xab, 8) is "0x000000ab".
inline std::string hex(std::uint64_t v, int digits) {
  char buf[24];
  std::snprintf(buf, sizeof buf, "0x%0*llx", digits, static_cast<unsigned long long>(v));
  return buf;
}

}  // namespace funnelfc::text
