// funnel-replay: feeds a run's recorded sensor samples to the control task and checks that its motor commands
// equal the recorded ones bit for bit. With --out, the replayed run is written as a run folder of its own
// (flight.ulg, ver_hw "replay", itself replayable).
//
// Exit status: 0 every step matches; 1 some step differs (the first difference is printed); 2 bad input (a flag,
// the scenario, a corrupt or truncated log, or a log recorded with another configuration), with one line.

#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <limits>
#include <memory>
#include <optional>

#include "cli.hpp"
#include "funnelfc/output/staged_output.hpp"
#include "funnelfc/sim/config_reader.hpp"
#include "funnelfc/sim/flight_log.hpp"
#include "funnelfc/sim/flight_ulog.hpp"
#include "funnelfc/sim/replay.hpp"
#include "funnelfc/sim/runner.hpp"
#include "funnelfc/sim/scenario.hpp"
#include "progress.hpp"

namespace {

constexpr int kMatch = 0;
constexpr int kMismatch = 1;
constexpr int kBadInput = 2;

namespace sim = funnelfc::sim;

/// --log names the file or the run folder that holds it.
std::filesystem::path logFile(const std::filesystem::path& given) {
  std::error_code ec;
  return std::filesystem::is_directory(given, ec) ? given / "flight.ulg" : given;
}

/// The replayed run's flight.ulg in a run folder of its own, staged beside --out until it is complete.
class ReplayOutput {
 public:
  ReplayOutput(const std::filesystem::path& out, bool force, const funnelfc::task::TaskConfig& config,
               const sim::FlightLog& log)
      : staged_(out, funnelfc::output::OutputKind::Folder,
                force ? funnelfc::output::Replace::Allow : funnelfc::output::Replace::Refuse, "--out"),
        ulog_((staged_.path() / "flight.ulg").string()),
        info_(sim::flightUlogInfo(config, log.header.scenario, "replay")) {
    info_.replay = log.header;  // the replayed run can itself be replayed
    info_.has_truth = false;    // a replay has no plant
    truth_.efficiency.fill(std::numeric_limits<float>::quiet_NaN());
  }
  void step(const funnelfc::hal::TelemetrySnapshot& s) {
    if (!ulog_.started()) {
      ulog_.start(info_, s.timestamp_us);
    }
    ulog_.write(s, truth_);
  }
  /// Closes flight.ulg and puts the folder into place; throws OutputError with one line.
  void commit() {
    if (!ulog_.started()) {
      ulog_.start(info_, info_.replay->arming_time_us);
    }
    if (!ulog_.close()) {
      throw funnelfc::output::OutputError(funnelfc::output::shown(staged_.target()) + ": writing flight.ulg failed (" +
                                          ulog_.failure() + ")");
    }
    staged_.commit();
  }

 private:
  funnelfc::output::StagedOutput staged_;
  sim::FlightUlog ulog_;
  sim::FlightUlogInfo info_;
  sim::PlantTruth truth_{};
};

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
  std::string out_dir;
  bool force = false;
  app.add_option("--scenario", scenario_path, "scenario file (TOML) the log was recorded with")->required();
  app.add_option("--log", log_path, "the run's flight.ulg, or its run folder")->required();
  app.add_option("--out", out_dir,
                 "run folder for the replayed run's flight.ulg (written beside it as <out>.partial and renamed into "
                 "place when complete)");
  app.add_flag("--force", force, "replace the folder --out names when it holds anything");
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
    const std::filesystem::path file = logFile(log_path);
    const funnelfc::sim::FlightLog log = funnelfc::sim::readFlightLog(file);
    if (const auto why = funnelfc::sim::headerMismatch(log.header, scenario.name, config)) {
      std::cerr << "funnel-replay: " << funnelfc::sim::printable(file.string()) << ": " << *why << '\n';
      return kBadInput;
    }
    std::unique_ptr<ReplayOutput> output;
    if (!out_dir.empty()) {
      output = std::make_unique<ReplayOutput>(out_dir, force, config, log);
    }
    funnelfc::apps::ProgressLine line(!quiet, "steps", "steps/s");
    const funnelfc::sim::ReplayResult result = funnelfc::sim::replayFlightLog(
        config, log,
        [&line](std::size_t done, std::size_t total) {
          line.update(static_cast<double>(done), static_cast<double>(total));
        },
        [&output](const funnelfc::hal::TelemetrySnapshot& s) {
          if (output) {
            output->step(s);
          }
        });
    line.clear();
    if (output) {
      output->commit();
    }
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
