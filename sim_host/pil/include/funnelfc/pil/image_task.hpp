#pragma once
/// @file
/// Processor in the loop as a remote task of the run core: the control task in a -pil firmware image under QEMU,
/// the plant on the host, one SENSOR frame per period answered by one MOTOR and one TELEMETRY frame. funnel-sim
/// --pil makes one and hands it to the run's options (sim::RunOptions::remote_task).

#include "funnelfc/pil/pil_link.hpp"
#include "funnelfc/sim/run_links.hpp"

namespace funnelfc::pil {

class ImageTask final : public sim::RemoteTask {
 public:
  /// @p options: the image, QEMU and the timeout; the captures are set from the run folder.
  explicit ImageTask(PilOptions options) : options_(std::move(options)) {}

  /// A PIL run is lockstep, and the image's configuration and reference are built in: --realtime, --await-arm
  /// and the overrides of the configuration are refused.
  void checkOptions(const sim::RunOptions& options) const override;
  sim::RunMetrics fly(const sim::Scenario& scenario, const sim::RunOptions& options, const task::TaskConfig& config,
                      sim::detail::RunSink& sink) override;

 private:
  PilOptions options_;
};

}  // namespace funnelfc::pil
