// Processor in the loop: the plant on the host, the control task in the firmware image under QEMU, one SENSOR
// frame per period answered by one MOTOR and one TELEMETRY frame (sim_host/pil, firmware/protocol).

#include <algorithm>
#include <chrono>
#include <string>
#include <vector>

#include "funnelfc/pil/pil_link.hpp"
#include "funnelfc/protocol/wire.hpp"
#include "funnelfc/sim/config_reader.hpp"
#include "run_core.hpp"

namespace funnelfc::sim::detail {
namespace {

using Clock = std::chrono::steady_clock;

}  // namespace

RunMetrics runPil(const Scenario& sc, const RunOptions& opt, const task::TaskConfig& cfg, RunSink& sink) {
  const PilOptions& po = *opt.pil;
  const std::uint32_t period_us = task::periodUs(cfg.rate_hz);
  if (period_us == 0) {
    throw RunError(sc.source.string() + ": field 'controller.control_rate_hz': value " + std::to_string(cfg.rate_hz) +
                   " is not allowed (expected a rate in [250, 8000] Hz)");
  }
  RunCore core(sc, opt, cfg, period_us);

  pil::PilOptions link_options;
  link_options.image = po.image;
  link_options.qemu = po.qemu;
  link_options.machine = po.machine;
  link_options.timeout = std::chrono::milliseconds(static_cast<std::int64_t>(po.timeout_s * 1000.0));
  PilReport report;
  report.image = po.image.string();
  report.machine = po.machine;
  if (!opt.out_dir.empty()) {
    link_options.capture_to_firmware = opt.out_dir / "uart_to_firmware.bin";
    link_options.capture_from_firmware = opt.out_dir / "uart_from_firmware.bin";
    report.capture_to_firmware = link_options.capture_to_firmware.filename().string();
    report.capture_from_firmware = link_options.capture_from_firmware.filename().string();
  }
  std::optional<pil::PilLink> link;
  try {
    link.emplace(link_options);
  } catch (const std::runtime_error& e) {
    throw RunError(std::string("--pil: ") + e.what());
  }

  std::vector<std::uint64_t> exchange_ns;
  exchange_ns.reserve(core.steps() + 1);
  pil::Answer answer;
  // @p step: the period, or -1 for the arming exchange (named in the message of a failed exchange).
  auto exchange = [&](protocol::SensorCommand command, std::uint64_t now_us, const RotorArray& rho,
                      std::int64_t step) {
    protocol::SensorFrame frame;
    frame.command = command;
    frame.sample = sampleFromPlant(core.state(), now_us);
    frame.efficiency = toFloat(rho);
    const auto sent = Clock::now();
    if (!link->exchange(frame, answer)) {
      throw RunError("--pil: " + (step < 0 ? std::string("arming") : "step " + std::to_string(step)) + ": " +
                     link->error());
    }
    exchange_ns.push_back(
        static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - sent).count()));
  };

  exchange(protocol::SensorCommand::Arm, 0, core.efficiency(0.0), -1);
  if (answer.motor.mode != hal::TaskMode::Armed) {
    throw RunError(po.image.string() + ": the image did not arm (mode " + hal::taskModeName(answer.motor.mode) +
                   "): its configuration refuses the scenario's initial state");
  }
  dds::DdsPublisher* bus = sink.bus();
  for (std::uint64_t k = 0; k < core.steps(); ++k) {
    const double t = core.time(k);
    const std::uint64_t now_us = k * period_us;
    const RotorArray rho = core.efficiency(t);  // the frame carries it, whether or not anything is published
    RunCore::prepareSink(sink, rho, true);
    exchange(protocol::SensorCommand::Step, now_us, rho, static_cast<std::int64_t>(k));
    const hal::TelemetrySnapshot snapshot = protocol::toTelemetrySnapshot(answer.telemetry);
    (void)sink.publish(snapshot);
    core.account(snapshot, t);
    if (bus != nullptr) {
      dds::Command c;
      while (bus->pollCommand(c)) {  // the image's reference is built in
        bus->reportNotApplied(c.sequence, "command " + std::to_string(c.sequence) + " (" +
                                              dds::commandKindName(c.kind) + "): not applied (a PIL run takes no commands)");
      }
      bus->publishStatus(dds::makeStatusReport(snapshot, true, core.faultFlags(t, rho, snapshot.mode), 0));
    }
    report.target_exec_max_ns = std::max(report.target_exec_max_ns, answer.telemetry.exec_last_ns);
    core.stepPlant(answer.motor.motors, t);
    core.report(k);
  }
  report.exchanges = exchange_ns.size();
  report.exchange_us = percentiles(std::move(exchange_ns));
  const protocol::DecoderCounters& host = link->hostCounters();
  report.host_frames_ok = host.frames_ok;
  report.host_frames_rejected = host.rejected();
  report.host_bytes_discarded = host.bytes_discarded;
  report.firmware_frames_ok = answer.motor.receiver.frames_ok;
  report.firmware_frames_rejected = answer.motor.receiver.frames_rejected;
  report.firmware_bytes_discarded = answer.motor.receiver.bytes_discarded;
  RunMetrics m = core.finish();
  m.pil = report;
  return m;
}

}  // namespace funnelfc::sim::detail
