// funnel-replay: feeds a run's recorded sensor samples to the control task and checks that its motor commands
// equal the recorded ones bit for bit.
//
// Exit status: 0 every step matches; 1 some step differs (the first difference is printed); 2 bad input (a flag,
// the scenario, a corrupt or truncated log, or a log recorded with another configuration), with one line.

#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>
#include <optional>

#include "cli.hpp"
#include "funnelfc/sim/config_reader.hpp"
#include "funnelfc/sim/flight_log.hpp"
#include "funnelfc/sim/replay.hpp"
#include "funnelfc/sim/runner.hpp"
#include "funnelfc/sim/scenario.hpp"
#include "progress.hpp"

namespace {

constexpr int kMatch = 0;
constexpr int kMismatch = 1;
constexpr int kBadInput = 2;

}  // namespace

// Outside its try blocks only CLI11's setup and std::bad_alloc can throw; std::terminate's message ends those.
// NOLINTNEXTLINE(bugprone-exception-escape): see above
int main(int argc, char** argv) {
  CLI::App app{"funnel-replay: replays a flight log through the control task and compares its motor outputs"};
  std::string scenario_path;
  std::string log_path;
  std::string switching;
  std::optional<std::uint32_t> rate_hz;
  std::optional<std::uint32_t> position_divider;
  bool quiet = false;
  app.add_option("--scenario", scenario_path, "scenario file (TOML) the log was recorded with")->required();
  app.add_option("--log", log_path, "flight log of the run (<run folder>/flight_log.bin)")->required();
  app.add_option("--switching", switching, "the switching override the run used: sign, sat or tanh");
  app.add_option("--rate-hz", rate_hz, "the control-rate override the run used [Hz]");
  app.add_option("--position-divider", position_divider, "the position-loop divider override the run used");
  app.add_flag("--quiet", quiet, "print nothing when every step matches (and no progress line)");
  if (const std::optional<int> done = funnelfc::apps::parseCommandLine(app, argc, argv, "funnel-replay")) {
    return *done;
  }

  try {
    const funnelfc::sim::Scenario scenario = funnelfc::sim::loadScenario(scenario_path);
    // The overrides of funnel-sim, applied the same way (effectiveConfig), so that its runs can be replayed.
    funnelfc::sim::RunOptions options;
    funnelfc::sim::setConfigOverrides(options, switching, rate_hz, position_divider);
    const funnelfc::task::TaskConfig config = funnelfc::sim::effectiveConfig(scenario, options);
    const funnelfc::sim::FlightLog log = funnelfc::sim::readFlightLog(log_path);
    if (const auto why = funnelfc::sim::headerMismatch(log.header, scenario.name, config)) {
      std::cerr << "funnel-replay: " << funnelfc::sim::printable(log_path) << ": " << *why << '\n';
      return kBadInput;
    }
    funnelfc::apps::ProgressLine line(!quiet, "steps", "steps/s");
    const funnelfc::sim::ReplayResult result =
        funnelfc::sim::replayFlightLog(config, log, [&line](std::size_t done, std::size_t total) {
          line.update(static_cast<double>(done), static_cast<double>(total));
        });
    line.clear();
    if (result.mismatches == 0 && quiet) {
      return kMatch;
    }
    std::printf("funnel-replay: %zu steps, %zu mismatches\n", result.steps, result.mismatches);
    if (result.first) {
      const funnelfc::sim::ReplayMismatch& m = *result.first;
      std::printf("  first mismatch: step %zu (t = %llu us), %s: recorded %s, replayed %s\n", m.step,
                  static_cast<unsigned long long>(m.timestamp_us), m.field.c_str(), m.recorded.c_str(),
                  m.replayed.c_str());
    }
    return result.mismatches == 0 ? kMatch : kMismatch;
  } catch (const std::exception& e) {  // ConfigError and anything else: one line, exit 2
    std::cerr << "funnel-replay: " << funnelfc::sim::printable(e.what()) << '\n';
    return kBadInput;
  }
}
