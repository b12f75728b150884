// funnel-sim: runs a scenario in software-in-the-loop and writes its run folder.

#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>
#include <unistd.h>

#include "funnelfc/sim/config_reader.hpp"
#include "funnelfc/sim/runner.hpp"
#include "funnelfc/sim/scenario.hpp"

namespace {

using funnelfc::sim::RunMetrics;

std::string cell(double v, const char* format = "%.4g") {
  if (!std::isfinite(v)) {
    return "-";
  }
  char buf[32];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

void printSummary(const funnelfc::sim::Scenario& sc, const RunMetrics& m, const std::string& out) {
  std::printf("funnel-sim: %s — %.1f s at %u Hz, switching %s, fault onset %s s\n", m.scenario.c_str(), m.duration_s,
              m.control_rate_hz, m.switching.c_str(), cell(m.fault_onset_s).c_str());
  std::printf("  %-6s %16s %14s %14s\n", "channel", "max |e/delta|", "funnel events", "rms error");
  for (std::size_t c = 0; c < 6; ++c) {
    const auto& ch = m.channels[c];
    std::printf("  %-6s %16s %14u %14s\n", funnelfc::sim::kChannelNames[c], cell(ch.max_funnel_ratio).c_str(),
                ch.funnel_events, cell(ch.rms_error).c_str());
  }
  std::printf("  position RMS [10,40) s    %s m\n", cell(m.position_rms_nominal_10_40).c_str());
  std::printf("  position RMS [45,80) s    %s m\n", cell(m.position_rms_post_fault_45_80).c_str());
  std::printf("  max 3D error after fault  %s m\n", cell(m.position_max_error_after_fault).c_str());
  std::printf("  recovery time             %s s\n", cell(m.recovery_time_s).c_str());
  std::printf("  chattering (IADU) thrust %s N, torques %s / %s / %s N·m\n", cell(m.chattering_iadu[3]).c_str(),
              cell(m.chattering_iadu[4]).c_str(), cell(m.chattering_iadu[5]).c_str(),
              cell(m.chattering_iadu[6]).c_str());
  std::printf("  saturated steps %llu, failsafe steps %llu, non-finite steps %llu, motor commands [%s, %s]\n",
              static_cast<unsigned long long>(m.saturated_steps), static_cast<unsigned long long>(m.failsafe_steps),
              static_cast<unsigned long long>(m.non_finite_steps), cell(m.motor_command_min).c_str(),
              cell(m.motor_command_max).c_str());
  std::printf("  wall time %.3f s, %.0fx real time\n", m.wall_time_s, m.realtime_factor);
  const std::vector<std::string> failed = m.spec4Failures();
  if (failed.empty()) {
    std::printf("  SPEC §4 criteria: all met\n");
  } else {
    std::printf("  SPEC §4 criteria: %zu not met\n", failed.size());
    for (const std::string& f : failed) {
      std::printf("    - %s\n", f.c_str());
    }
  }
  if (!out.empty()) {
    std::printf("  run folder: %s (telemetry.csv, metrics.json)\n", out.c_str());
  }
  (void)sc;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"funnel-sim: PPC-NFTSMC quadrotor software-in-the-loop runner"};
  std::string scenario_path;
  std::string out_dir;
  std::string switching;
  bool no_faults = false;
  bool no_disturbances = false;
  bool no_csv = false;
  bool quiet = false;
  bool check = false;
  app.add_option("--scenario", scenario_path, "scenario file (TOML)")->required();
  app.add_option("--out", out_dir, "run folder for telemetry.csv and metrics.json");
  app.add_option("--switching", switching, "override the switching function: sign, sat or tanh");
  app.add_flag("--no-faults", no_faults, "run without the scenario's rotor faults");
  app.add_flag("--no-disturbances", no_disturbances, "run without the scenario's disturbances");
  app.add_flag("--no-csv", no_csv, "do not record telemetry.csv");
  app.add_flag("--quiet", quiet, "no progress and no summary");
  app.add_flag("--check", check, "exit 1 when a SPEC §4 criterion is not met");
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp&) {
    std::cout << app.help();
    return 0;
  } catch (const CLI::ParseError& e) {
    std::cerr << "funnel-sim: " << funnelfc::sim::printable(e.what()) << " (see --help)\n";
    return 2;
  }

  try {
    const funnelfc::sim::Scenario scenario = funnelfc::sim::loadScenario(scenario_path);
    funnelfc::sim::RunOptions options;
    options.faults = !no_faults;
    options.disturbances = !no_disturbances;
    options.out_dir = out_dir;
    options.write_csv = !no_csv;
    if (!switching.empty()) {
      options.switching = funnelfc::sim::parseSwitching(switching, "--switching");
    }
    if (!quiet && isatty(STDERR_FILENO) != 0) {
      options.progress = [](double t, double total) {
        std::fprintf(stderr, "\r  %.1f / %.1f s (%.0f%%)", t, total, 100.0 * t / total);
        std::fflush(stderr);
      };
    }
    const funnelfc::sim::RunResult result = funnelfc::sim::runScenario(scenario, options);
    if (options.progress) {
      std::fprintf(stderr, "\r%40s\r", "");
    }
    if (!quiet) {
      printSummary(scenario, result.metrics, out_dir);
    }
    return check && !result.metrics.spec4Failures().empty() ? 1 : 0;
  } catch (const std::exception& e) {  // ConfigError, RunError and anything else: one line, exit 2
    std::cerr << "funnel-sim: " << funnelfc::sim::printable(e.what()) << '\n';
    return 2;
  }
}
