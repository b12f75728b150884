#pragma once
/// @file
/// Text for one-line messages, shared by the host libraries (configuration, run, DDS commands).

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

}  // namespace funnelfc::text
