#pragma once
// Command-line parsing shared by the funnelfc tools.

#include <CLI/CLI.hpp>
#include <iostream>
#include <optional>

#include "funnelfc/sim/config_reader.hpp"

namespace funnelfc::apps {

inline constexpr int kExitBadInput = 2;

/// Parses @p argv into @p app. Returns the exit status when the tool is done: 0 after printing --help, or
/// kExitBadInput after one line `<tool>: <what is wrong> (see --help)` on stderr; nullopt when it goes on.
inline std::optional<int> parseCommandLine(CLI::App& app, int argc, char** argv, const char* tool) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp&) {
    std::cout << app.help();
    return 0;
  } catch (const CLI::ParseError& e) {
    std::cerr << tool << ": " << sim::printable(e.what()) << " (see --help)\n";
    return kExitBadInput;
  }
  return std::nullopt;
}

}  // namespace funnelfc::apps
