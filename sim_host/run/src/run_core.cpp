#include "funnelfc/sim/run_core.hpp"

#include <algorithm>
#include <bit>
#include <cmath>

#include "funnelfc/sim/config_reader.hpp"

namespace funnelfc::sim::detail {

Percentiles percentiles(std::vector<std::uint64_t> values_ns) {
  if (values_ns.empty()) {
    return {};
  }
  std::sort(values_ns.begin(), values_ns.end());
  auto at = [&](double q) {
    // NOLINTNEXTLINE(bugprone-incorrect-roundings): the argument is ≥ 0; nearest rank, as reported so far
    const auto i = static_cast<std::size_t>(q * static_cast<double>(values_ns.size() - 1) + 0.5);
    return static_cast<double>(values_ns[i]) * 1e-3;
  };
  return {at(0.5), at(0.99), static_cast<double>(values_ns.back()) * 1e-3};
}

RunCore::RunCore(const Scenario& sc, const RunOptions& opt, const task::TaskConfig& cfg, std::uint32_t period_us)
    : sc_(sc), opt_(opt), plant_(sc.plant, sc.initial), period_us_(period_us),
      period_s_(static_cast<double>(period_us) * 1e-6) {
  if (opt.faults && !sc.faults.steps.empty()) {
    env_.efficiency = &sc.faults;
    onset_ = sc.faults.steps.front().time_s;
  }
  if (opt.disturbances && !sc.disturbances.terms.empty()) {
    env_.disturbance = &sc.disturbances;
    for (const DisturbanceTerm& d : sc.disturbances.terms) {
      onset_ = onset_ < 0.0 ? d.start_s : std::min(onset_, d.start_s);
    }
  }
  steps_ = static_cast<std::uint64_t>(std::llround(sc.duration_s / period_s_));
  if (steps_ == 0) {
    throw RunError(sc.source.string() + ": field 'scenario.duration_s': value " + showNumber(sc.duration_s) +
                   " is not allowed (expected at least one control period, " + showNumber(period_s_) + " s)");
  }
  double position_delta_inf = 1e300;
  for (std::size_t c = 0; c < 3; ++c) {
    position_delta_inf = std::min(position_delta_inf, static_cast<double>(cfg.controller.gains[c].funnel.delta_inf));
  }
  metrics_.emplace(onset_, position_delta_inf, period_s_);
}

RotorArray RunCore::efficiency(double t_s) const {
  return env_.efficiency != nullptr ? env_.efficiency->evaluate(t_s) : RotorArray{1.0, 1.0, 1.0, 1.0};
}

PlantTruth RunCore::truth(double t_s, const RotorArray& rho) const {
  PlantTruth truth;
  for (std::size_t i = 0; i < rho.size(); ++i) {
    truth.efficiency[i] = static_cast<float>(rho[i]);
  }
  if (env_.disturbance != nullptr) {
    const DisturbanceVector d = env_.disturbance->evaluate(t_s);
    for (std::size_t c = 0; c < truth.disturbance.size(); ++c) {
      truth.disturbance[c] = static_cast<float>(d[static_cast<Eigen::Index>(c)]);
    }
  }
  return truth;
}

void RunCore::prepareSink(RunSink& sink, Pacing pacing) {
  if (pacing == Pacing::Lockstep && sink.publishing()) {
    sink.waitForRoom();
  }
}

std::uint32_t RunCore::faultFlags(double t_s, const RotorArray& rho, hal::TaskMode mode) const {
  std::uint32_t faults = 0;
  if (rho[0] < 1.0 || rho[1] < 1.0 || rho[2] < 1.0 || rho[3] < 1.0) {
    faults |= ground::kFaultRotorEfficiency;
  }
  if (env_.disturbance != nullptr && onset_ >= 0.0 && t_s >= onset_) {
    faults |= ground::kFaultDisturbance;
  }
  if (mode == hal::TaskMode::Failsafe) {
    faults |= ground::kFaultFailsafe;
  }
  return faults;
}

void RunCore::account(const hal::TelemetrySnapshot& snapshot, double t_s) {
  metrics_->add(snapshot, t_s);
  hashOutputs(snapshot);
}

void RunCore::stepPlant(const hal::MotorCommand& command, double t_s) {
  const RotorArray omega{command.rotor_speed_rad_s[0], command.rotor_speed_rad_s[1], command.rotor_speed_rad_s[2],
                         command.rotor_speed_rad_s[3]};
  plant_.step(omega, t_s, period_s_, sc_.plant_substeps, env_);
  ++periods_;
}

void RunCore::report(std::uint64_t k) {
  if (opt_.progress && (k & 1023U) == 0 && std::chrono::steady_clock::now() >= next_report_) {
    opt_.progress(time(k), sc_.duration_s);
    next_report_ = std::chrono::steady_clock::now() + std::chrono::seconds(1);
  }
}

RunMetrics RunCore::finish() const {
  RunMetrics m;
  metrics_->finish(m);
  m.control_output_hash = output_hash_;
  m.duration_s = static_cast<double>(periods_) * period_s_;
  if (periods_ < steps_) {  // only a DISARM command or RunOptions::stop end a run early
    m.ended = stopRequested() ? RunEnd::Interrupted : RunEnd::Disarmed;
  }
  return m;
}

/// FNV-1a over the bit patterns of every control output (motor commands, wrench, mode), a 32-bit word at a
/// time, step by step.
void RunCore::hashOutputs(const hal::TelemetrySnapshot& s) {
  auto mix = [this](std::uint32_t word) { output_hash_ = (output_hash_ ^ word) * 1099511628211ULL; };
  for (std::size_t i = 0; i < hal::kRotorCount; ++i) {
    mix(std::bit_cast<std::uint32_t>(s.motors.rotor_speed_rad_s[i]));
    mix(std::bit_cast<std::uint32_t>(s.motors.normalized[i]));
  }
  mix(std::bit_cast<std::uint32_t>(s.thrust_n));
  for (const float torque : s.torque_nm) {
    mix(std::bit_cast<std::uint32_t>(torque));
  }
  mix(static_cast<std::uint32_t>(s.mode));
}

}  // namespace funnelfc::sim::detail
