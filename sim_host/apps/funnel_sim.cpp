// funnel-sim: runs a scenario in software-in-the-loop and writes its run folder.

#include <signal.h>
#include <unistd.h>
#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>

#include "cli.hpp"
#include "funnelfc/dds/run_link.hpp"
#include "funnelfc/pil/image_task.hpp"
#include "funnelfc/sim/config_reader.hpp"
#include "funnelfc/sim/runner.hpp"
#include "funnelfc/sim/scenario.hpp"
#include "progress.hpp"

namespace {

using funnelfc::sim::RunMetrics;

using funnelfc::apps::g_stop;
using funnelfc::apps::installStopHandlers;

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
  std::printf("  wall time %.3f s, %.3gx real time\n", m.wall_time_s, m.realtime_factor);
  const funnelfc::hal::LoopStats& loop = m.loop;
  if (m.realtime) {
    const double mean =
        loop.periods > 0 ? static_cast<double>(loop.exec_total_ns) / static_cast<double>(loop.periods) : 0.0;
    std::printf(
        "  loop: %llu periods, exec %.2f / %.2f / %.2f us (min/mean/max), cpu load %.2f%%, overruns %u, "
        "missed deadlines %u\n",
        static_cast<unsigned long long>(loop.periods), loop.exec_min_ns * 1e-3, mean * 1e-3, loop.exec_max_ns * 1e-3,
        100.0 * loop.cpu_load, loop.overruns, loop.missed_deadlines);
    const auto& rt = *m.realtime;
    std::printf(
        "  real time (%s late ticks): period jitter p50 %.1f / p99 %.1f / max %.1f us, wake latency p50 %.1f / "
        "p99 %.1f / max %.1f us, skipped periods %llu\n",
        rt.late_policy.c_str(), rt.period_jitter_us.p50, rt.period_jitter_us.p99, rt.period_jitter_us.max,
        rt.wake_latency_us.p50, rt.wake_latency_us.p99, rt.wake_latency_us.max,
        static_cast<unsigned long long>(rt.skipped_periods));
    std::printf("  jitter histogram [us]:");
    for (std::size_t b = 0; b < funnelfc::hal::kJitterBins; ++b) {
      if (b + 1 < funnelfc::hal::kJitterBins) {
        std::printf(" <%u:%u", funnelfc::hal::kJitterBinEdgesUs[b], loop.jitter_histogram[b]);
      } else {
        std::printf(" >=%u:%u", funnelfc::hal::kJitterBinEdgesUs[b - 1], loop.jitter_histogram[b]);
      }
    }
    std::printf("\n");
    for (const std::string& note : rt.notes) {
      std::printf("  note: %s\n", note.c_str());
    }
  }
  if (m.pil) {
    const auto& p = *m.pil;
    std::printf(
        "  pil: %s on %s over %s, %llu exchanges, round trip p50 %.1f / p99 %.1f / max %.1f us; host decoder %llu ok, "
        "%llu rejected; image receiver %u ok, %u rejected\n",
        p.image.c_str(), p.machine.c_str(), p.transport.c_str(), static_cast<unsigned long long>(p.exchanges),
        p.exchange_us.p50, p.exchange_us.p99, p.exchange_us.max, static_cast<unsigned long long>(p.host_frames_ok),
        static_cast<unsigned long long>(p.host_frames_rejected), p.firmware_frames_ok, p.firmware_frames_rejected);
  }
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

/// Exit status of a run ended by SIGINT or SIGTERM (128 + SIGINT, as a shell reports it).
constexpr int kExitInterrupted = 130;

// Outside its try blocks only CLI11's setup and std::bad_alloc can throw; std::terminate's message ends those.
// NOLINTNEXTLINE(bugprone-exception-escape): see above
int main(int argc, char** argv) {
  CLI::App app{"funnel-sim: PPC-NFTSMC quadrotor software-in-the-loop runner"};
  std::string scenario_path;
  std::string out_dir;
  std::string switching;
  bool no_faults = false;
  bool no_disturbances = false;
  bool no_csv = false;
  bool no_ulog = false;
  bool dds = false;
  funnelfc::dds::RunLinkOptions dds_options;
  bool await_arm = false;
  std::optional<double> await_timeout_s;
  std::string pil_image;
  funnelfc::pil::PilOptions pil_options;
  double pil_timeout_s = 5.0;
  std::string pil_transport = "semihosting";
  bool quiet = false;
  bool force = false;
  bool check = false;
  bool realtime = false;
  std::string late_policy = "skip";
  std::optional<std::uint32_t> rate_hz;
  std::optional<std::uint32_t> position_divider;
  std::optional<double> duration_s;
  app.add_option("--scenario", scenario_path, "scenario file (TOML)")->required();
  app.add_option("--out", out_dir,
                 "run folder for telemetry.csv, flight.ulg and metrics.json (written beside it as <out>.partial "
                 "and renamed into place when the run is complete)");
  app.add_flag("--force", force,
               "replace the finished run that --out holds (it is kept until the new one is complete)");
  app.add_option("--switching", switching, "override the switching function: sign, sat or tanh");
  app.add_flag("--no-faults", no_faults, "run without the scenario's rotor faults");
  app.add_flag("--no-disturbances", no_disturbances, "run without the scenario's disturbances");
  app.add_flag("--no-csv", no_csv, "do not record telemetry.csv");
  app.add_flag("--no-ulog", no_ulog,
               "do not record flight.ulg (PX4's ULog with the replay records funnel-replay reads; docs/ulog.md)");
  app.add_flag("--quiet", quiet, "no progress and no summary");
  app.add_flag("--check", check, "exit 1 when a SPEC §4 criterion is not met");
  app.add_flag("--realtime", realtime, "pace the loop by CLOCK_MONOTONIC (absolute deadlines) instead of lockstep");
  app.add_option("--late-policy", late_policy,
                 "real time: late ticks are skipped (skip) or run back to back (catch-up)");
  app.add_option("--rate-hz", rate_hz, "control rate [Hz], 250..8000 with a whole-microsecond period");
  app.add_option("--position-divider", position_divider, "run the position loop every N-th period (1..8)");
  app.add_option("--duration", duration_s, "override the scenario's duration [s]");
  app.add_flag("--dds", dds, "publish telemetry and status on DDS (rt/<namespace>/telemetry, rt/<namespace>/status)");
  app.add_option("--dds-domain", dds_options.domain_id, "DDS domain id (default 0)");
  app.add_option("--dds-namespace", dds_options.ns, "vehicle namespace of the topics (default quad0)");
  app.add_option("--dds-profile", dds_options.profile_file, "Fast DDS XML profile file overriding the QoS");
  app.add_option("--dds-security", dds_options.enclave,
                 "DDS Security: the vehicle's enclave folder (identity, CA, signed governance and permissions; "
                 "tools/dds_security_setup.sh makes one)");
  app.add_option("--dds-decimation", dds_options.decimation, "publish every N-th control step (default 1)");
  app.add_option("--dds-wait-reader", dds_options.wait_reader_s,
                 "before arming, wait up to this many seconds for a telemetry subscriber (default 0: do not wait)");
  app.add_option("--pil", pil_image,
                 "processor in the loop: fly this firmware image (funnelfc-<board>-pil.elf) under QEMU against the "
                 "host plant, in lockstep over --pil-transport");
  app.add_option("--pil-qemu", pil_options.qemu, "QEMU binary for --pil (default qemu-system-arm)");
  app.add_option("--pil-machine", pil_options.machine, "QEMU machine for --pil (default netduinoplus2)");
  app.add_option("--pil-transport", pil_transport,
                 "--pil: the frames' way, semihosting (QEMU's semihosting console, a frame per call: the default) "
                 "or uart (the image's UART, as on a vehicle; many times slower under QEMU)");
  app.add_option("--pil-timeout", pil_timeout_s,
                 "--pil: seconds to wait for QEMU's start and for each answer (default 5)");
  app.add_flag("--await-arm", await_arm,
               "with --dds: start disarmed, wait for ARM on rt/<namespace>/command (SET_SCENARIO may come first), "
               "then hold the starting point until START");
  app.add_option("--await-timeout", await_timeout_s,
                 "give up waiting for ARM after this many seconds (default: never)");
  if (const std::optional<int> done = funnelfc::apps::parseCommandLine(app, argc, argv, "funnel-sim")) {
    return *done;
  }

  try {
    const funnelfc::sim::Scenario scenario = funnelfc::sim::loadScenario(scenario_path);
    funnelfc::sim::RunOptions options;
    options.faults = !no_faults;
    options.disturbances = !no_disturbances;
    if (app.count("--out") > 0 && out_dir.empty()) {
      throw funnelfc::sim::ConfigError("--out: value \"\" is not allowed (expected a path to a run folder)");
    }
    if (app.count("--switching") > 0 && switching.empty()) {
      throw funnelfc::sim::ConfigError(
          "--switching: value \"\" is not allowed (expected \"sign\", \"sat\" or \"tanh\")");
    }
    if (force && out_dir.empty()) {
      throw funnelfc::sim::ConfigError("--force: only with --out");
    }
    options.out_dir = out_dir;
    options.replace_output = force;
    options.stop = &g_stop;
    options.realtime = realtime;
    if (late_policy == "skip" || late_policy == "catch-up") {
      options.late_policy =
          late_policy == "skip" ? funnelfc::task::LatePolicy::Skip : funnelfc::task::LatePolicy::CatchUp;
    } else {
      throw funnelfc::sim::ConfigError("--late-policy: value \"" + funnelfc::sim::printable(late_policy) +
                                       "\" is not allowed (expected \"skip\" or \"catch-up\")");
    }
    funnelfc::sim::setConfigOverrides(options, switching, rate_hz, position_divider);
    if (duration_s && !(*duration_s > 0.0 && *duration_s <= 1e6)) {
      throw funnelfc::sim::ConfigError("--duration: value " + funnelfc::sim::showNumber(*duration_s) +
                                       " is not allowed (expected a duration in (0, 1e6] s)");
    }
    options.duration_s = duration_s;
    if (!(dds_options.wait_reader_s >= 0.0 && dds_options.wait_reader_s <= 3600.0)) {
      throw funnelfc::sim::ConfigError("--dds-wait-reader: value " +
                                       funnelfc::sim::showNumber(dds_options.wait_reader_s) +
                                       " is not allowed (expected a time in [0, 3600] s)");
    }
    if (app.count("--dds-security") > 0 && (!dds || dds_options.enclave.empty())) {
      throw funnelfc::sim::ConfigError(dds ? "--dds-security: value \"\" is not allowed (expected an enclave folder)"
                                           : "--dds-security: only with --dds");
    }
    if (await_arm && !dds) {
      throw funnelfc::sim::RunError("--await-arm: needs --dds (the ARM command arrives on DDS)");
    }
    options.await_arm = await_arm;
    if (!pil_image.empty()) {
      if (!(pil_timeout_s > 0.0 && pil_timeout_s <= 600.0)) {
        throw funnelfc::sim::ConfigError("--pil-timeout: value " + funnelfc::sim::showNumber(pil_timeout_s) +
                                         " is not allowed (expected a time in (0, 600] s)");
      }
      if (pil_transport == "semihosting" || pil_transport == "uart") {
        pil_options.transport =
            pil_transport == "uart" ? funnelfc::pil::PilTransport::Uart : funnelfc::pil::PilTransport::Semihosting;
      } else {
        throw funnelfc::sim::ConfigError("--pil-transport: value \"" + funnelfc::sim::printable(pil_transport) +
                                         "\" is not allowed (expected \"semihosting\" or \"uart\")");
      }
      pil_options.image = pil_image;
      pil_options.timeout = std::chrono::milliseconds(static_cast<std::int64_t>(pil_timeout_s * 1000.0));
    }
    if (await_timeout_s) {
      if (!(*await_timeout_s > 0.0 && *await_timeout_s <= 1e6)) {
        throw funnelfc::sim::ConfigError("--await-timeout: value " + funnelfc::sim::showNumber(*await_timeout_s) +
                                         " is not allowed (expected a time in (0, 1e6] s)");
      }
      if (!await_arm) {
        throw funnelfc::sim::ConfigError("--await-timeout: only with --await-arm");
      }
      options.await_timeout_s = *await_timeout_s;
    }
    options.write_csv = !no_csv;
    options.write_ulog = !no_ulog;
    funnelfc::apps::ProgressLine line(!quiet, "s", "x real time");
    if (line.shown()) {  // cleared when it goes, also on an error: the error's line starts on a line of its own
      options.progress = [&line](double t, double total) { line.update(t, total); };
    }
    // The edges plug in here: the image as the task (--pil), DDS as observer and command source (--dds).
    std::optional<funnelfc::pil::ImageTask> image;
    if (!pil_image.empty()) {
      image.emplace(pil_options);
      options.remote_task = &*image;
    }
    std::unique_ptr<funnelfc::dds::RunLink> link;
    if (dds) {
      link = std::make_unique<funnelfc::dds::RunLink>(dds_options);
      link->attach(options);
      link->waitForReader();
    }
    installStopHandlers();
    const funnelfc::sim::RunResult result = funnelfc::sim::runScenario(scenario, options);
    if (link) {
      link->shutdown();
    }
    line.clear();
    if (!quiet) {
      printSummary(scenario, result.metrics, out_dir);
      if (link) {
        std::printf(
            "  dds: %llu telemetry samples published, %llu dropped by the queue, %d reader(s) matched at arming\n",
            static_cast<unsigned long long>(link->publisher().telemetryPublished()),
            static_cast<unsigned long long>(link->publisher().telemetryDrops()), std::max(link->readersAtStart(), 0));
      }
    }
    return check && !result.metrics.spec4Failures().empty() ? 1 : 0;
  } catch (const funnelfc::sim::RunInterrupted& e) {  // a signal: the old run folder is as it was
    std::cerr << "funnel-sim: " << funnelfc::text::oneLine(e.what()) << '\n';
    return kExitInterrupted;
  } catch (const std::exception& e) {  // ConfigError, RunError and anything else: one line, exit 2
    std::cerr << "funnel-sim: " << funnelfc::text::oneLine(e.what()) << '\n';
    return 2;
  }
}
