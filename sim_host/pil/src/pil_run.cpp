// Processor in the loop: the plant on the host, the control task in the firmware image under QEMU, one SENSOR
// frame (the true state) or RAW_SENSOR frame (the simulated IMU and pose fix, for an image that flies on its
// estimator) per period, answered by one MOTOR and one TELEMETRY frame (sim_host/pil, firmware/protocol).

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <string>
#include <tuple>
#include <vector>

#include "funnelfc/hal/sample_sensors.hpp"
#include "funnelfc/pil/image_task.hpp"
#include "funnelfc/pil/pil_link.hpp"
#include "funnelfc/protocol/wire.hpp"
#include "funnelfc/sim/config_reader.hpp"
#include "funnelfc/sim/run_core.hpp"
#include "funnelfc/sim/runner.hpp"
#include "funnelfc/task/config_fingerprint.hpp"

namespace funnelfc::pil {
namespace {

using Clock = std::chrono::steady_clock;

std::string hex(std::uint32_t v) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%08x", v);
  return buf;
}

/// What differs between the configuration the image announced in its HELLO and the scenario's, or empty.
std::string fingerprintMismatch(const protocol::HelloFrame& image, const task::ConfigFingerprint& scenario) {
  std::string out;
  auto add = [&out](const std::string& what) { out += (out.empty() ? "" : "; ") + what; };
  if (image.state_source != static_cast<std::uint8_t>(scenario.state_source)) {
    const auto name = [](std::uint32_t source) { return source == 0 ? "the true state" : "its estimator"; };
    add(std::string("state source differs: image flies on ") + name(image.state_source) + ", scenario on " +
        name(static_cast<std::uint8_t>(scenario.state_source)));
  }
  if (image.rate_hz != scenario.rate_hz) {
    add("control rate differs: image " + std::to_string(image.rate_hz) + " Hz, scenario " +
        std::to_string(scenario.rate_hz) + " Hz");
  }
  const std::array<std::tuple<const char*, std::uint32_t, std::uint32_t>, 7> sections = {{
      {"vehicle", image.vehicle, scenario.vehicle},
      {"limits", image.limits, scenario.limits},
      {"gains", image.gains, scenario.gains},
      {"settings", image.settings, scenario.settings},
      {"failsafe", image.failsafe, scenario.failsafe},
      {"reference", image.reference, scenario.reference},
      {"estimator settings", image.estimator, scenario.estimator},
  }};
  for (const auto& [name, in_image, in_scenario] : sections) {
    if (in_image != in_scenario) {
      add(std::string(name) + " differ: image " + hex(in_image) + ", scenario " + hex(in_scenario));
    }
  }
  if (out.empty() && image.whole != scenario.whole()) {
    add("fingerprint differs: image " + hex(image.whole) + ", scenario " + hex(scenario.whole()));
  }
  return out;
}

}  // namespace

using sim::RotorArray;
using sim::RunError;

void ImageTask::checkOptions(const sim::RunOptions& opt) const {
  const char* refused = opt.realtime           ? "--realtime"
                        : opt.await_arm        ? "--await-arm"
                        : opt.switching        ? "--switching"
                        : opt.rate_hz          ? "--rate-hz"
                        : opt.position_divider ? "--position-divider"
                                               : nullptr;
  if (refused != nullptr) {
    throw RunError(std::string("--pil: ") + refused +
                   " is not possible (a PIL run is lockstep, and the image's configuration is built in)");
  }
}

sim::RunMetrics ImageTask::fly(const sim::Scenario& sc, const sim::RunOptions& opt, const task::TaskConfig& cfg,
                               sim::detail::RunSink& sink) {
  if (const task::ConfigCheck check = task::validateConfig(cfg); !check.ok()) {
    throw RunError(sim::configCheckLine(sc.source.string(), check));
  }
  const std::uint32_t period_us = task::periodUs(cfg.rate_hz);
  sim::detail::RunCore core(sc, opt, cfg, period_us);

  PilOptions link_options = options_;
  sim::PilReport report;
  report.image = options_.image.string();
  report.machine = options_.machine;
  report.transport = transportName(options_.transport);
  if (!opt.out_dir.empty()) {
    link_options.capture_to_firmware = opt.out_dir / "uart_to_firmware.bin";
    link_options.capture_from_firmware = opt.out_dir / "uart_from_firmware.bin";
    report.capture_to_firmware = link_options.capture_to_firmware.filename().string();
    report.capture_from_firmware = link_options.capture_from_firmware.filename().string();
  }
  std::optional<PilLink> link;
  try {
    link.emplace(link_options);
  } catch (const std::runtime_error& e) {
    throw RunError(std::string("--pil: ") + e.what());
  }
  // The image flies its built-in configuration: refuse a scenario that describes another one.
  if (const std::string mismatch = fingerprintMismatch(link->hello(), task::fingerprintOf(cfg)); !mismatch.empty()) {
    throw RunError("--pil: the image flies another configuration than " + sc.source.string() + " (" + mismatch + ")");
  }

  if (sim::RunRecorder* recorder = sink.recorder(); recorder != nullptr && opt.write_ulog) {
    recorder->startUlog(sim::flightUlogInfo(cfg, sc.name, "PIL " + options_.machine));
  }
  std::vector<std::uint64_t> exchange_ns;
  exchange_ns.reserve(core.steps() + 1);
  Answer answer;
  // What the run core senses for the task, as SITL's board takes it (the true state sample; with [sensors] the
  // period's IMU sample and the latest fix), sent as the frame the image reads: SENSOR or RAW_SENSOR.
  hal::SampleSensors staged;
  const bool raw = cfg.state_source == task::StateSource::Estimator;
  // @p step: the period, or -1 for the arming exchange (named in the message of a failed exchange).
  auto exchange = [&](protocol::SensorCommand command, double t, std::uint64_t now_us, std::int64_t step) {
    // The plant feels the command of the last answer until the next one (SITL's board().motors().latest()).
    core.sense(t, now_us, answer.motor.motors, staged,
               step < 0 ? sim::detail::RunCore::SenseAt::Arming : sim::detail::RunCore::SenseAt::Period);
    const auto sent = Clock::now();
    bool answered = false;
    if (raw) {
      protocol::RawSensorFrame frame;
      frame.command = command;
      frame.timestamp_us = now_us;
      (void)staged.readImu(frame.imu);  // set by every sense() with [sensors], which Estimator requires
      frame.fix_present = staged.readPoseFix(frame.fix) ? 1U : 0U;
      answered = link->exchange(frame, answer);
    } else {
      protocol::SensorFrame frame;
      frame.command = command;
      (void)staged.read(frame.sample);  // set by every sense()
      answered = link->exchange(frame, answer);
    }
    if (!answered) {
      throw RunError("--pil: " + (step < 0 ? std::string("arming") : "step " + std::to_string(step)) + ": " +
                     link->error());
    }
    exchange_ns.push_back(
        static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - sent).count()));
  };

  exchange(protocol::SensorCommand::Arm, 0.0, 0, -1);
  if (answer.motor.mode != hal::TaskMode::Armed) {
    throw RunError(options_.image.string() + ": the image did not arm (mode " + hal::taskModeName(answer.motor.mode) +
                   "): its configuration refuses the scenario's initial state");
  }
  sim::RunObserver* observer = sink.observer();
  for (std::uint64_t k = 0; k < core.steps() && !core.stopRequested(); ++k) {
    const double t = core.time(k);
    const std::uint64_t now_us = k * period_us;
    const RotorArray rho = core.efficiency(t);
    sim::detail::RunCore::prepareSink(sink, sim::detail::Pacing::Lockstep);
    exchange(protocol::SensorCommand::Step, t, now_us, static_cast<std::int64_t>(k));
    // The image knows nothing of the plant's truth: the host pairs the period's TELEMETRY frame with its own.
    const hal::TelemetrySnapshot snapshot = protocol::toTelemetrySnapshot(answer.telemetry);
    (void)sink.publish(snapshot, core.truth(t, rho));
    core.account(snapshot, t);
    if (opt.commands != nullptr) {
      ground::Command c;
      while (opt.commands->poll(c)) {  // the image's reference is built in
        opt.commands->reportNotApplied(c.sequence, "command " + std::to_string(c.sequence) + " (" +
                                                       ground::commandKindName(c.kind) +
                                                       "): not applied (a PIL run takes no commands)");
      }
    }
    if (observer != nullptr) {
      observer->publishStatus(ground::makeStatusReport(snapshot, true, core.faultFlags(t, rho, snapshot.mode), 0));
    }
    report.target_exec_max_ns = std::max(report.target_exec_max_ns, answer.telemetry.exec_last_ns);
    core.stepPlant(answer.motor.motors, t);
    core.report(k);
  }
  report.exchanges = exchange_ns.size();
  report.exchange_us = sim::detail::percentiles(std::move(exchange_ns));
  const protocol::DecoderCounters& host = link->hostCounters();
  report.host_frames_ok = host.frames_ok;
  report.host_frames_rejected = host.rejected();
  report.host_bytes_discarded = host.bytes_discarded;
  report.firmware_frames_ok = answer.motor.receiver.frames_ok;
  report.firmware_frames_rejected = answer.motor.receiver.frames_rejected;
  report.firmware_bytes_discarded = answer.motor.receiver.bytes_discarded;
  sim::RunMetrics m = core.finish();
  if (m.estimation) {  // the estimator's counters of the last period the image reported (SITL reads the task's)
    m.estimation->rejected_fixes = answer.telemetry.snapshot.estimator.fixes_rejected;
    m.estimation->fused_fixes = answer.telemetry.snapshot.estimator.fixes_fused;
  }
  m.pil = report;
  return m;
}

}  // namespace funnelfc::pil
