/// @file
/// The benchmark image: the cost of one control step, counted on the target. It runs the flight image's closed
/// loop (the control task from the control timer's interrupt against the on-board model, flying on its estimator
/// with the vehicle's controller, ppc_nftsmc) six times, one pass per controller kind or variant, and in the same
/// interrupt and on the same inputs measures with the board's cycle counter (a free-running 32-bit timer):
///  - pass 1, ppc_nftsmc (the task's own kind):
///    - task_step: task::ControlTask::step (HAL reads and writes, checks, the estimator, the chain, telemetry
///      snapshot);
///    - estimator: estimation::Eskf::predict plus, on a step with a fix not fused yet, Eskf::fuse, on a second
///      filter fed the task's IMU sample and fix (aligned on the task's arming records; its output must equal the
///      task's estimator's bit for bit, checked every step); estimator_predict and estimator_fuse are its two
///      sections (fuse: the steps with a fix only), estimator their sum per step;
///    - chain: control::ControlChain::update on a second chain fed the task's inputs (the task's estimate; its
///      output must equal the task's, checked every step);
///    - the chain's parts through the public API of firmware/control, in ControlChain::update's order:
///      position_loop (3 × ChannelLaw on the position channels, with the trajectory), attitude_reference
///      (thrustAttitude, the roll/pitch command filters, the yaw reference), attitude_loop (3 × ChannelLaw on the
///      attitude channels), mixer (Mixer::mix);
///  - pass 2, nftsmc: chain_nftsmc, the second chain configured as the vehicle's controller with only its kind
///    changed, fed the task's inputs, and its parts position_loop_nftsmc, attitude_reference_nftsmc,
///    attitude_loop_nftsmc, mixer_nftsmc (the same parts on the error itself, LawInput::Raw);
///  - pass 3, pid_cascade: chain_pid_cascade, likewise (its gains the vehicle file's [pid_cascade]), and its parts
///    cascade_pid_cascade (PidCascade::update), funnel_monitor_pid_cascade (6 × ChannelLaw::monitor on the
///    cascade's errors), mixer_pid_cascade (Mixer::mix of the cascade's wrench);
///  - passes 4 to 6, the robust variant and its two learning laws alone (the default campaign's ppc_robust,
///    ppc_integral and ppc_adaptive: control::robustVariant() and control::robustPart() of the vehicle's
///    controller): chain_ppc_robust, chain_ppc_integral, chain_ppc_adaptive, the whole chain only (their parts are
///    the paper's, with the learning inside ChannelLaw).
/// In every pass the parts' mixer output and funnel statuses must equal the chain's bit for bit, checked every
/// step, so the parts measure what the chain does. The other kinds do not fly the vehicle: like the default chain,
/// they are fed what the task's ppc_nftsmc chain flies on. Every pass restarts the closed loop from rest at the
/// same phase of the clock, so the task flies the same run in each; a fingerprint of the chain's inputs (time,
/// period, state) over each pass must equal the first pass's. Each measured section runs with interrupts masked;
/// the counter's read overhead is calibrated and subtracted, and a block of 1000 NOPs checks the
/// tick-to-instruction conversion. One chain and one set of parts serve all six passes (configured and started
/// again for each pass): with two filters, static RAM has no room for more chains.
///
/// Under QEMU (`-icount shift=0`) the netduinoplus2 timers count at 1 GHz of virtual time and virtual time moves
/// 1 ns per instruction, so one tick is one instruction. Output, one line per part, then the result:
///   FUNNELFC COST part=chain min=... mean=... max=... samples=800 unit=ticks
///   FUNNELFC RESULT PASS ... (tools/fw_cost.py turns these into fw_cost.json)

#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>

#include "funnelfc/app/image.hpp"
#include "funnelfc/control/attitude_reference.hpp"
#include "funnelfc/control/channel_law.hpp"
#include "funnelfc/control/command_filter.hpp"
#include "funnelfc/control/control_chain.hpp"
#include "funnelfc/control/mixer.hpp"
#include "funnelfc/control/robust_variant.hpp"
#include "funnelfc/estimation/eskf.hpp"
#include "funnelfc/hal/stm32/cortex_m.hpp"
#include "funnelfc/hal/stm32/startup.hpp"
#include "funnelfc/task/control_task.hpp"

namespace funnelfc::app {
namespace {

constexpr std::uint32_t kSteps = 800;
constexpr std::uint32_t kFaultStep = kSteps / 2;
constexpr float kPeriodS = 1.0F / static_cast<float>(bsp::kControlRateHz);
constexpr std::uint32_t kNopBlock = 1000;
constexpr std::uint32_t kChainTargetInstructions = 4000;      // budget of the whole chain on the Cortex-M4F (max)
constexpr std::uint32_t kEstimatorTargetInstructions = 4000;  // budget of the estimator on the Cortex-M4F (mean)

/// min / mean / max of one measured section [ticks].
struct CostStats {
  std::uint32_t min = 0xFFFF'FFFFU;
  std::uint32_t max = 0;
  std::uint64_t total = 0;
  std::uint32_t samples = 0;
  void add(std::uint32_t ticks) {
    min = ticks < min ? ticks : min;
    max = ticks > max ? ticks : max;
    total += ticks;
    ++samples;
  }
  [[nodiscard]] std::uint32_t mean() const { return samples == 0 ? 0 : static_cast<std::uint32_t>(total / samples); }
};

std::uint32_t g_overhead = 0;  // ticks of two back-to-back counter reads

/// Ticks spent in @p work, read overhead removed; interrupts masked throughout.
template <class Work>
std::uint32_t measure(Work&& work) {
  const hal::stm32::cortex_m::InterruptLock lock;
  const std::uint32_t start = CycleCounter::now();
  work();
  const std::uint32_t end = CycleCounter::now();
  const std::uint32_t ticks = end - start;
  return ticks > g_overhead ? ticks - g_overhead : 0U;
}

float clampAbs(float value, float limit) { return value > limit ? limit : (value < -limit ? -limit : value); }

/// The chain's parts, driven through the public API of firmware/control exactly as ControlChain::update does for
/// the configuration's kind: the position loop, attitude reference, attitude loop and mixer of the sliding-mode
/// kinds (ppc_nftsmc, nftsmc), or the cascade, the funnels monitoring it and the mixer (pid_cascade).
class ChainParts {
 public:
  void configure(const control::ControllerConfig& c) {
    kind_ = c.kind;
    vehicle_ = c.vehicle;
    limits_ = c.limits;
    const control::LawInput input =
        c.kind == control::ControllerKind::Nftsmc ? control::LawInput::Raw : control::LawInput::Transformed;
    for (std::size_t ch = 0; ch < laws_.size(); ++ch) {
      laws_[ch].configure(c.gains[ch], c.settings, input);
    }
    for (control::CommandFilter& f : filters_) {
      f.configure(c.filter_natural_frequency, c.filter_damping);
    }
    mixer_.configure(c.mixer);
    pid_.configure(c.pid, c.vehicle, c.limits);
    mixer_saturated_ = false;
    tan_tilt_max_ = std::tan(c.limits.tilt_max_rad);
    const control::VehicleModel& v = c.vehicle;
    const Eigen::Vector3f in = control::toEigen(v.inertia);
    drag_per_mass_ = control::toEigen(v.linear_drag) / v.mass_kg;
    gyro_ = {(in.y() - in.z()) / in.x(), (in.z() - in.x()) / in.y(), (in.x() - in.y()) / in.z()};
    angular_drag_ = control::toEigen(v.angular_drag).cwiseQuotient(in);
  }

  bool start(float t, const control::VehicleState& s, const control::Trajectory& traj) {
    reference_ = control::TrajectorySampler{};  // as ControlChain::start
    for (int axis = 0; axis < 3; ++axis) {
      const float e0 = s.position(axis) - traj.evaluate(axis, t).value;
      if (laws_[static_cast<unsigned>(axis)].start(t, e0) != control::StartResult::Ok) {
        return false;
      }
    }
    std::array<float, 3> attitude_ref{};
    if (kind_ == control::ControllerKind::PidCascade) {
      // As ControlChain::start: one period of no length gives the cascade's first setpoint, and the reset after it
      // leaves the cascade as it starts.
      pid_.reset(t, s, traj);
      control::PidOutput first{};
      pid_.update(t, 0.0F, s, traj, false, first);
      pid_.reset(t, s, traj);
      mixer_saturated_ = false;
      attitude_ref = {first.reference[control::kRoll], first.reference[control::kPitch],
                      first.reference[control::kYaw]};
    } else {
      positionLoop(t, s, traj);
      const float yaw_ref = traj.evaluate(control::kAxisYaw, t).value;
      const control::ThrustAttitude ta = thrustAttitude(yaw_ref);
      filters_[0].reset(ta.roll_rad);
      filters_[1].reset(ta.pitch_rad);
      attitude_ref = {ta.roll_rad, ta.pitch_rad, yaw_ref};
    }
    const std::array<float, 3> e0 = {s.attitude.x() - attitude_ref[0], s.attitude.y() - attitude_ref[1],
                                     control::wrapAngle(s.attitude.z() - attitude_ref[2])};
    for (unsigned axis = 0; axis < 3; ++axis) {
      if (laws_[3 + axis].start(t, e0[axis]) != control::StartResult::Ok) {
        return false;
      }
    }
    return true;
  }

  /// Part 1: the position channels' laws and their limits.
  void positionLoop(float t, const control::VehicleState& s, const control::Trajectory& traj) {
    for (int axis = 0; axis < 3; ++axis) {
      const auto u = static_cast<unsigned>(axis);
      const control::AxisReference ref = reference_.evaluate(traj, axis, t);
      const control::ChannelPlant plant{-drag_per_mass_(axis) * s.velocity(axis), 1.0F};
      const float raw =
          laws_[u].update(t, s.position(axis) - ref.value, s.velocity(axis) - ref.rate, ref.accel, plant, status_[u]);
      accel_(axis) = clampAbs(raw, limits_.accel_max[u]);
    }
  }

  /// Part 2: thrust and roll/pitch reference (eqs. (8)–(9)), command filters, yaw reference.
  void attitudeReference(float t, float dt, const control::Trajectory& traj) {
    yaw_ = reference_.evaluate(traj, control::kAxisYaw, t);
    ta_ = thrustAttitude(yaw_.value);
    roll_ = filters_[0].update(ta_.roll_rad, dt);
    pitch_ = filters_[1].update(ta_.pitch_rad, dt);
  }

  /// Part 3: the attitude channels' laws with the model's drift and their limits.
  void attitudeLoop(float t, const control::VehicleState& s) {
    const Eigen::Vector3f& rate = s.attitude_rate;
    const control::Vec3& inertia = vehicle_.inertia;
    const std::array<float, 3> drift = {
        rate.y() * rate.z() * gyro_.x() - angular_drag_.x() * rate.x(),
        rate.x() * rate.z() * gyro_.y() - angular_drag_.y() * rate.y(),
        rate.x() * rate.y() * gyro_.z() - angular_drag_.z() * rate.z(),
    };
    const std::array<control::AxisReference, 3> ref = {control::AxisReference{roll_.value, roll_.rate, roll_.accel},
                                                       control::AxisReference{pitch_.value, pitch_.rate, pitch_.accel},
                                                       yaw_};
    for (int axis = 0; axis < 3; ++axis) {
      const auto u = static_cast<unsigned>(axis);
      float e = s.attitude(axis) - ref[u].value;
      if (axis == 2) {
        e = control::wrapAngle(e);
      }
      const control::ChannelPlant plant{drift[u], inertia[u]};
      const float raw = laws_[3 + u].update(t, e, rate(axis) - ref[u].rate, ref[u].accel, plant, status_[3 + u]);
      torque_(axis) = clampAbs(raw, limits_.torque_max[u]);
    }
  }

  /// Part 4: the mixer.
  void mix() { mixer_out_ = mixer_.mix(Eigen::Vector4f(ta_.thrust_n, torque_.x(), torque_.y(), torque_.z())); }

  /// Kind pid_cascade, part 1: the cascade (position P, velocity PID, attitude P, body-rate PID), its rate
  /// integrators frozen when the last mix saturated.
  void cascade(float t, float dt, const control::VehicleState& s, const control::Trajectory& traj) {
    pid_out_ = control::PidOutput{};
    pid_.update(t, dt, s, traj, mixer_saturated_, pid_out_);
  }

  /// Kind pid_cascade, part 2: the six funnels watching the cascade's errors (positions against the reference,
  /// attitudes against the cascade's setpoint).
  void monitor(float t, const control::VehicleState& s, const control::Trajectory& traj) {
    for (int axis = 0; axis < 3; ++axis) {
      const auto u = static_cast<unsigned>(axis);
      const control::AxisReference ref = traj.evaluate(axis, t);
      laws_[u].monitor(t, s.position(axis) - ref.value, s.velocity(axis) - ref.rate, status_[u]);
      status_[u].command = pid_out_.accel_cmd(axis);
      const unsigned ch = 3 + u;
      float e = s.attitude(axis) - pid_out_.reference[ch];
      float e_dot = s.attitude_rate(axis);
      if (axis == 2) {
        e = control::wrapAngle(e);
        e_dot -= traj.evaluate(control::kAxisYaw, t).rate;
      }
      laws_[ch].monitor(t, e, e_dot, status_[ch]);
      status_[ch].command = pid_out_.torque_nm(axis);
    }
  }

  /// Kind pid_cascade, part 3: the mixer on the cascade's wrench.
  void mixCascade() {
    mixer_out_ = mixer_.mix(
        Eigen::Vector4f(pid_out_.thrust_n, pid_out_.torque_nm.x(), pid_out_.torque_nm.y(), pid_out_.torque_nm.z()));
    mixer_saturated_ = mixer_out_.saturated;
  }

  [[nodiscard]] const control::MixerOutput& mixerOutput() const { return mixer_out_; }
  [[nodiscard]] const std::array<control::ChannelStatus, 6>& channels() const { return status_; }

 private:
  control::ThrustAttitude thrustAttitude(float yaw_ref) const {
    return control::thrustAttitude(accel_, yaw_ref, vehicle_.mass_kg, vehicle_.gravity, tan_tilt_max_,
                                   limits_.min_vertical_accel);
  }

  control::ControllerKind kind_ = control::ControllerKind::PpcNftsmc;
  control::VehicleModel vehicle_{};  // what the parts need of the configuration after configure() (RAM)
  control::ControlLimits limits_{};
  std::array<control::ChannelLaw, 6> laws_{};
  std::array<control::ChannelStatus, 6> status_{};
  std::array<control::CommandFilter, 2> filters_{};
  control::TrajectorySampler reference_{};
  control::Mixer mixer_{};
  control::PidCascade pid_{};
  control::PidOutput pid_out_{};
  bool mixer_saturated_ = false;  // the last mix was limited: the cascade's rate integrators freeze
  float tan_tilt_max_ = 0.5F;
  Eigen::Vector3f drag_per_mass_{0.0F, 0.0F, 0.0F};
  Eigen::Vector3f gyro_{0.0F, 0.0F, 0.0F};
  Eigen::Vector3f angular_drag_{0.0F, 0.0F, 0.0F};
  Eigen::Vector3f accel_{0.0F, 0.0F, 0.0F};
  Eigen::Vector3f torque_{0.0F, 0.0F, 0.0F};
  control::AxisReference yaw_{};
  control::ThrustAttitude ta_{};
  control::FilteredCommand roll_{};
  control::FilteredCommand pitch_{};
  control::MixerOutput mixer_out_{};
};

enum Part : std::uint8_t {
  kTaskStep,
  kChain,
  kPositionLoop,
  kAttitudeReference,
  kAttitudeLoop,
  kMixer,
  kEstimator,
  kEstimatorPredict,
  kEstimatorFuse,
  kChainNftsmc,
  kPositionLoopNftsmc,
  kAttitudeReferenceNftsmc,
  kAttitudeLoopNftsmc,
  kMixerNftsmc,
  kChainPidCascade,
  kCascadePidCascade,
  kFunnelMonitorPidCascade,
  kMixerPidCascade,
  kChainPpcRobust,
  kChainPpcIntegral,
  kChainPpcAdaptive,
  kPartCount
};
constexpr std::array<const char*, kPartCount> kPartNames = {"task_step",
                                                            "chain",
                                                            "position_loop",
                                                            "attitude_reference",
                                                            "attitude_loop",
                                                            "mixer",
                                                            "estimator",
                                                            "estimator_predict",
                                                            "estimator_fuse",
                                                            "chain_nftsmc",
                                                            "position_loop_nftsmc",
                                                            "attitude_reference_nftsmc",
                                                            "attitude_loop_nftsmc",
                                                            "mixer_nftsmc",
                                                            "chain_pid_cascade",
                                                            "cascade_pid_cascade",
                                                            "funnel_monitor_pid_cascade",
                                                            "mixer_pid_cascade",
                                                            "chain_ppc_robust",
                                                            "chain_ppc_integral",
                                                            "chain_ppc_adaptive"};

/// The vehicle's controller (the image's, generated from its file) with only its kind changed.
consteval control::ControllerConfig controllerOfKind(control::ControllerKind kind) {
  control::ControllerConfig c = kFlightConfig.controller;
  c.kind = kind;
  return c;
}

/// One pass of the closed loop: the kind the second chain and the parts run, and where their counts go (the
/// sliding-mode kinds: chain, position loop, attitude reference, attitude loop, mixer; pid_cascade: chain,
/// cascade, funnel monitor, mixer, and kPartCount for the part it does not have). The robust variant's pass costs
/// the whole chain only (all parts kPartCount): its parts are the paper's with the learning inside ChannelLaw.
struct Pass {
  control::ControllerConfig controller;
  Part chain;
  std::array<Part, 4> parts;
};
constexpr std::array<Pass, 6> kPasses = {{
    {controllerOfKind(control::ControllerKind::PpcNftsmc),
     kChain,
     {kPositionLoop, kAttitudeReference, kAttitudeLoop, kMixer}},
    {controllerOfKind(control::ControllerKind::Nftsmc),
     kChainNftsmc,
     {kPositionLoopNftsmc, kAttitudeReferenceNftsmc, kAttitudeLoopNftsmc, kMixerNftsmc}},
    {controllerOfKind(control::ControllerKind::PidCascade),
     kChainPidCascade,
     {kCascadePidCascade, kFunnelMonitorPidCascade, kMixerPidCascade, kPartCount}},
    {control::robustVariant(kFlightConfig.controller),
     kChainPpcRobust,
     {kPartCount, kPartCount, kPartCount, kPartCount}},
    {control::robustPart(kFlightConfig.controller, control::RobustPart::IntegralOnly),
     kChainPpcIntegral,
     {kPartCount, kPartCount, kPartCount, kPartCount}},
    {control::robustPart(kFlightConfig.controller, control::RobustPart::AdaptiveOnly),
     kChainPpcAdaptive,
     {kPartCount, kPartCount, kPartCount, kPartCount}},
}};
constexpr std::uint32_t kPassCount = kPasses.size();
// QEMU's STM32 timer model keeps its count's origin in 32 bits of ticks of its 1 GHz clock: a control timer
// (re)started after 2^32 ns (4.29 s) of virtual time fires at the wrong times (the pass then fails safe on a lost
// fix). Every pass restarts the timer, so every pass must start before then: with 6 passes, 800 steps each.
static_assert(static_cast<std::uint64_t>(kPassCount - 1U) * kSteps * 1'000'000'000ULL / bsp::kControlRateHz <=
                  4'000'000'000ULL,
              "the last pass would start after 4 s of virtual time (QEMU's timer origin; see above)");

static_assert(vehicle::kLawVariant == control::LawVariant::Paper,
              "the benchmark's first pass is the paper's law and its robust pass applies the rule to the paper's "
              "numbers: build it from a vehicle file with [controller] variant = \"paper\"");
static_assert(
    kFlightConfig.controller.kind == control::ControllerKind::PpcNftsmc,
    "the benchmark's first pass is the task's own kind, ppc_nftsmc, whose chain it checks against the task's");
// The cascade's gains come from the vehicle file's [pid_cascade] table (tools/vehicle_gen.py): none is zero.
constexpr bool pidGainsSet(const control::PidCascadeGains& g) {
  bool set = g.xy_p > 0.0F && g.z_p > 0.0F && g.xy_vel_p > 0.0F && g.xy_vel_i > 0.0F && g.z_vel_p > 0.0F &&
             g.z_vel_i > 0.0F && g.roll_p > 0.0F && g.pitch_p > 0.0F && g.yaw_p > 0.0F;
  for (unsigned i = 0; i < 3; ++i) {
    set = set && g.rate_p[i] > 0.0F && g.rate_i[i] > 0.0F && g.torque_scale_nm[i] > 0.0F;
  }
  return set;
}
static_assert(pidGainsSet(kPasses[2].controller.pid), "the pid_cascade pass has a zero gain");
/// The configuration with @p controller passes the firmware's rules.
consteval bool acceptedWith(const control::ControllerConfig& controller) {
  task::TaskConfig c = kFlightConfig;
  c.controller = controller;
  return task::validateConfig(c).ok();
}
static_assert(acceptedWith(kPasses[1].controller) && acceptedWith(kPasses[2].controller),
              "the vehicle's configuration with kind nftsmc or pid_cascade breaks a rule of task::validateConfig");
static_assert(acceptedWith(kPasses[3].controller) && acceptedWith(kPasses[4].controller) &&
                  acceptedWith(kPasses[5].controller),
              "the vehicle's configuration as the robust variant or one of its parts breaks a rule of "
              "task::validateConfig");
constexpr bool sameBits(float a, float b) { return std::bit_cast<std::uint32_t>(a) == std::bit_cast<std::uint32_t>(b); }
/// Pass @p p was built as the robust rule says, channel by channel (GCC 12 constant evaluation): the rule's gains,
/// its integral rate if @p integral (else 0), its K̂ rate if @p adaptive (else 0), and the rule's heading and limits
/// only for the whole variant (both).
consteval bool robustPassBuilt(std::uint32_t p, bool integral, bool adaptive) {
  const control::ControllerConfig& c = kPasses[p].controller;
  const control::RobustRule& rule = control::kRobustRule;
  bool built = true;
  for (unsigned ch = 0; ch < control::kChannelCount; ++ch) {
    const control::ChannelGains gains = control::robustGains(kFlightConfig.controller.gains[ch], rule.channels[ch]);
    const control::ChannelAdaptation want = control::robustAdaptation(gains, rule.channels[ch], rule.k_leak);
    built = built && sameBits(c.adaptation[ch].bias_rate, integral ? want.bias_rate : 0.0F) &&
            sameBits(c.adaptation[ch].k_rate, adaptive ? want.k_rate : 0.0F) &&
            sameBits(c.adaptation[ch].k_leak, want.k_leak) && sameBits(c.gains[ch].k_s, gains.k_s) &&
            sameBits(c.gains[ch].k_robust, gains.k_robust) && sameBits(c.gains[ch].boundary, gains.boundary) &&
            sameBits(c.gains[ch].funnel.delta0, kFlightConfig.controller.gains[ch].funnel.delta0) &&
            want.bias_rate > 0.0F && want.k_rate > 0.0F;
  }
  const bool whole = integral && adaptive;
  return built && c.measured_heading == whole && c.limits.accel_from_thrust == whole;
}
static_assert(robustPassBuilt(3, true, true), "the robust pass's settings differ from control::robustVariant()'s rule");
static_assert(robustPassBuilt(4, true, false) && robustPassBuilt(5, false, true),
              "the passes of one learning law differ from control::robustPart()'s rule");

/// The model's rotor efficiencies before the fault (OnboardModel's own at start).
constexpr std::array<float, 4> kHealthyEfficiency = {1.0F, 1.0F, 1.0F, 1.0F};
constexpr std::uint32_t kFnvOffset = 2166136261U;
constexpr std::uint32_t kFnvPrime = 16777619U;

task::ControlTask<McuBoard> g_task{mcuBoard()};
estimation::Eskf g_estimator;
std::uint32_t g_estimator_fix_sequence = 0;
// One chain and one set of parts for every pass, configured for the pass's kind: a chain is about 1.8 KB, and
// with two filters (about 11 KB each) the image's static RAM is near the board's 32 KiB budget.
control::ControlChain g_chain;
ChainParts g_parts;
// The configuration stays in flash, and the parts keep only what they need of it.
const task::TaskConfig& g_config = kFlightConfig;
std::array<CostStats, kPartCount> g_cost{};
volatile std::uint32_t g_pass = 0;
volatile std::uint32_t g_steps = 0;  // of this pass
volatile bool g_pass_done = false;
std::array<std::uint32_t, kPassCount> g_input_fingerprint{};
std::array<bool, kPassCount> g_pass_armed{};
std::uint32_t g_chain_mismatch = 0;
std::uint32_t g_parts_mismatch = 0;
std::uint32_t g_estimator_mismatch = 0;

bool sameRotors(const control::MixerOutput& a, const control::MixerOutput& b) {
  return std::memcmp(a.rotor_speed_rad_s.data(), b.rotor_speed_rad_s.data(), sizeof(a.rotor_speed_rad_s)) == 0 &&
         std::memcmp(a.normalized.data(), b.normalized.data(), sizeof(a.normalized)) == 0;
}

bool sameBits(const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
  return std::memcmp(a.data(), b.data(), 3 * sizeof(float)) == 0;
}

bool sameOutput(const estimation::EstimatorOutput& a, const estimation::EstimatorOutput& b) {
  return std::memcmp(a.attitude_q.coeffs().data(), b.attitude_q.coeffs().data(), 4 * sizeof(float)) == 0 &&
         sameBits(a.position, b.position) && sameBits(a.velocity, b.velocity) && sameBits(a.attitude, b.attitude) &&
         sameBits(a.attitude_rate, b.attitude_rate) && sameBits(a.body_rate, b.body_rate);
}

/// The funnels' part of the channels' statuses, bit for bit: error, δ, e/δ, ξ, ξ̇, command and event count.
bool sameFunnels(const std::array<control::ChannelStatus, 6>& a, const std::array<control::ChannelStatus, 6>& b) {
  for (std::size_t ch = 0; ch < a.size(); ++ch) {
    const std::array<float, 6> fa = {a[ch].error, a[ch].delta, a[ch].ratio, a[ch].xi, a[ch].xi_dot, a[ch].command};
    const std::array<float, 6> fb = {b[ch].error, b[ch].delta, b[ch].ratio, b[ch].xi, b[ch].xi_dot, b[ch].command};
    if (std::memcmp(fa.data(), fb.data(), sizeof(fa)) != 0 || a[ch].funnel_events != b[ch].funnel_events) {
      return false;
    }
  }
  return true;
}

/// FNV-1a over the bits of one step's chain inputs (time, period, state), chained over a pass.
std::uint32_t fingerprint(std::uint32_t hash, float t, float dt, const control::VehicleState& s) {
  const std::array<float, 14> values = {t,
                                        dt,
                                        s.position.x(),
                                        s.position.y(),
                                        s.position.z(),
                                        s.velocity.x(),
                                        s.velocity.y(),
                                        s.velocity.z(),
                                        s.attitude.x(),
                                        s.attitude.y(),
                                        s.attitude.z(),
                                        s.attitude_rate.x(),
                                        s.attitude_rate.y(),
                                        s.attitude_rate.z()};
  std::array<unsigned char, sizeof(values)> bytes{};
  std::memcpy(bytes.data(), values.data(), sizeof(values));
  for (const unsigned char byte : bytes) {
    hash = (hash ^ byte) * kFnvPrime;
  }
  return hash;
}

/// The estimator's step on the task's records of this period, as the task runs it: predict on the IMU sample,
/// fuse the fix when its sequence is new.
void measureEstimator(const hal::ImuSample& imu, bool have_fix, const hal::PoseFix& fix) {
  const std::uint32_t predict = measure([&] { g_estimator.predict(imu); });
  g_cost[kEstimatorPredict].add(predict);
  std::uint32_t fuse = 0;
  if (have_fix && fix.sequence != g_estimator_fix_sequence) {
    g_estimator_fix_sequence = fix.sequence;
    fuse = measure([&] { (void)g_estimator.fuse(fix); });
    g_cost[kEstimatorFuse].add(fuse);
  }
  g_cost[kEstimator].add(predict + fuse);
  if (!sameOutput(g_estimator.output(), g_task.estimator().output())) {
    ++g_estimator_mismatch;
  }
}

/// The parts of @p pass's kind on this step's inputs; their mixer output and funnels against the chain's @p out
/// and @p status.
void measureParts(const Pass& pass, float t, float dt, const control::VehicleState& state,
                  const control::Trajectory& traj, const control::ChainOutput& out,
                  const control::ChainStatus& status) {
  if (pass.parts[0] == kPartCount) {
    return;  // a pass that costs the whole chain only
  }
  if (pass.controller.kind == control::ControllerKind::PidCascade) {
    g_cost[pass.parts[0]].add(measure([&] { g_parts.cascade(t, dt, state, traj); }));
    g_cost[pass.parts[1]].add(measure([&] { g_parts.monitor(t, state, traj); }));
    g_cost[pass.parts[2]].add(measure([] { g_parts.mixCascade(); }));
  } else {
    g_cost[pass.parts[0]].add(measure([&] { g_parts.positionLoop(t, state, traj); }));
    g_cost[pass.parts[1]].add(measure([&] { g_parts.attitudeReference(t, dt, traj); }));
    g_cost[pass.parts[2]].add(measure([&] { g_parts.attitudeLoop(t, state); }));
    g_cost[pass.parts[3]].add(measure([] { g_parts.mix(); }));
  }
  if (!sameRotors(g_parts.mixerOutput(), out.mixer) || !sameFunnels(g_parts.channels(), status.channels)) {
    ++g_parts_mismatch;
  }
}

void controlInterrupt() {
  ControlTimer::acknowledge();
  McuBoard& b = mcuBoard();
  if (g_steps == kFaultStep) {
    b.sensors().model().setEfficiency(kFaultEfficiency);
  }
  b.sensors().advance(b.motors().latest().rotor_speed_rad_s, kPeriodS, b.clock().nowNs() / 1000U);
  const std::uint32_t task_ticks = measure([] { g_task.step(); });
  // From here on the work depends on the pass; none of it feeds the task (the loop's next period starts from the
  // timer, the model and the task alone).
  const std::uint32_t p = g_pass;
  const Pass& pass = kPasses[p];

  // The same records the task's estimator had: this period's IMU sample and the latest fix.
  hal::ImuSample imu{};
  hal::PoseFix fix{};
  (void)b.sensors().readImu(imu);
  const bool have_fix = b.sensors().readPoseFix(fix);
  if (p == 0) {
    g_cost[kTaskStep].add(task_ticks);
    measureEstimator(imu, have_fix, fix);
  }

  // The same inputs the task's chain had: its estimate, its time and period.
  const control::VehicleState state =
      task::toVehicleState(task::sampleOf(g_task.estimator().output(), imu.timestamp_us));
  const float t = g_task.snapshot().time_s;
  const float dt = static_cast<float>(g_task.periodUs()) * 1e-6F;
  const control::Trajectory& traj = g_config.trajectory;
  g_input_fingerprint[p] = fingerprint(g_input_fingerprint[p], t, dt, state);
  control::ChainOutput out{};
  control::ChainStatus status{};
  g_cost[pass.chain].add(measure([&] { g_chain.update(t, dt, state, traj, out, status); }));
  if (p == 0 && !sameRotors(out.mixer, g_task.chainOutput().mixer)) {
    ++g_chain_mismatch;  // the task's own kind: the second chain must do what the task's did
  }
  measureParts(pass, t, dt, state, traj, out, status);
  g_steps = g_steps + 1U;
  if (g_steps >= kSteps) {
    g_pass_armed[p] = g_task.mode() == hal::TaskMode::Armed;
    ControlTimer::stop();
    g_pass_done = true;
  }
}

/// Read overhead: the least of back-to-back counter reads.
std::uint32_t calibrateOverhead() {
  std::uint32_t least = 0xFFFF'FFFFU;
  for (int i = 0; i < 64; ++i) {
    const hal::stm32::cortex_m::InterruptLock lock;
    const std::uint32_t a = CycleCounter::now();
    const std::uint32_t b = CycleCounter::now();
    least = b - a < least ? b - a : least;
  }
  return least;
}

/// Ticks of kNopBlock NOPs, overhead removed: kNopBlock when one tick is one instruction.
std::uint32_t measureNops() {
  return measure([] { asm volatile(".rept 1000\n nop\n .endr" ::: "memory"); });
}
static_assert(kNopBlock == 1000, "the asm block above has 1000 NOPs");

/// Sleeps until the SysTick clock wraps and returns right after the wake-up: the control timer is stopped between
/// passes, so the wrap's interrupt is the only one, and every pass leaves here at the same phase of the clock.
void waitForClockWrap() {
  const std::uint64_t wrap = clock().nowNs() / Clock::kNsPerWrap;
  do {
    hal::stm32::cortex_m::waitForInterrupt();
  } while (clock().nowNs() / Clock::kNsPerWrap == wrap);
}

/// The bench's own objects for pass @p p, from the records the task armed on: the second filter, and the chain and
/// parts of the pass's kind, started at controller time 0 from the estimate the task armed on.
void startBench(std::uint32_t p) {
  const Pass& pass = kPasses[p];
  const hal::ImuSample& imu = g_task.armingImu();
  const hal::PoseFix& fix = g_task.armingFix();
  g_estimator.configure(g_config.estimator, static_cast<float>(g_task.periodUs()) * 1e-6F,
                        g_config.controller.vehicle.gravity);
  if (g_estimator.initialize(imu, fix) != estimation::AlignResult::Ok) {
    failEarly("bench", "align", p);
  }
  g_estimator_fix_sequence = fix.sequence;
  const control::VehicleState state =
      task::toVehicleState(task::sampleOf(g_task.estimator().output(), imu.timestamp_us));
  g_chain.configure(pass.controller);
  g_parts.configure(pass.controller);
  const bool split = pass.parts[0] != kPartCount;
  if (g_chain.start(0.0F, state, g_config.trajectory).result != control::StartResult::Ok ||
      (split && !g_parts.start(0.0F, state, g_config.trajectory))) {
    failEarly("bench", "start", p);
  }
}

/// One pass: the closed loop from rest, armed at the same phase of the clock as every other pass (what runs from
/// the wrap to the timer's start is the same code in every pass), so that the task flies the same run and the
/// chain of the pass's kind sees the same inputs; kSteps periods.
void runPass(std::uint32_t p) {
  McuBoard& b = mcuBoard();
  g_pass = p;
  g_steps = 0;
  g_pass_done = false;
  g_input_fingerprint[p] = kFnvOffset;
  waitForClockWrap();
  b.motors().write(task::safeMotorCommand());
  b.sensors().model().setEfficiency(kHealthyEfficiency);
  b.sensors().reset(ModelState{});
  b.sensors().advance(b.motors().latest().rotor_speed_rad_s, 0.0F, b.clock().nowNs() / 1000U);
  if (const task::TaskError e = g_task.configure(g_config); e != task::TaskError::None) {
    failEarly("bench", "configure", static_cast<unsigned>(e));
  }
  if (const task::TaskError e = g_task.arm(); e != task::TaskError::None) {
    failEarly("bench", "arm", static_cast<unsigned>(e));
  }
  hal::stm32::cortex_m::dataSyncBarrier();
  ControlTimer::start();
  // Within the first period: the bench's objects are ready before the first interrupt uses them.
  startBench(p);
  if (g_steps != 0U) {
    failEarly("bench", "setup", p);
  }
  while (!g_pass_done) {
    hal::TelemetrySnapshot dropped{};
    while (b.telemetry().pop(dropped)) {
    }
    uart().drain();
    hal::stm32::cortex_m::waitForInterrupt();
  }
}

}  // namespace

[[gnu::section(".isr_vector"), gnu::used]] constinit const auto kVectorTable = imageVectorTable(
    std::array{hal::stm32::IrqHandler{static_cast<std::uint16_t>(ControlTimer::kIrq), &controlInterrupt}});

}  // namespace funnelfc::app

extern "C" [[noreturn]] void funnelfcAppMain() {
  using namespace funnelfc;
  using namespace funnelfc::app;
  const hal::stm32::ClockStatus clock_status = startImage();
  printBoot("bench", clock_status);
  g_overhead = calibrateOverhead();
  const std::uint32_t nops = measureNops();

  mcuBoard().sensors().model().configure(g_config.controller);
  for (std::uint32_t p = 0; p < kPassCount; ++p) {
    runPass(p);
  }

  for (std::size_t p = 0; p < kPartCount; ++p) {
    const CostStats& c = g_cost[p];
    TextLine line;
    line.text("FUNNELFC COST part=")
        .text(kPartNames[p])
        .text(" min=")
        .u(c.min)
        .text(" mean=")
        .u(c.mean())
        .text(" max=")
        .u(c.max)
        .text(" samples=")
        .u(c.samples)
        .text(" unit=ticks");
    print(line.view());
  }
  std::uint32_t input_mismatch = 0;
  bool armed = true;
  for (std::uint32_t p = 0; p < kPassCount; ++p) {
    input_mismatch += g_input_fingerprint[p] != g_input_fingerprint[0] ? 1U : 0U;
    armed = armed && g_pass_armed[p];
  }
  const bool calibrated = nops == kNopBlock;
  const bool within_target = g_cost[kChain].max <= kChainTargetInstructions;
  const bool estimator_within_target = g_cost[kEstimator].mean() <= kEstimatorTargetInstructions;
  const bool pass = g_steps == kSteps && g_chain_mismatch == 0 && g_parts_mismatch == 0 && g_estimator_mismatch == 0 &&
                    input_mismatch == 0 && calibrated && armed;
  TextLine line;
  line.text("FUNNELFC RESULT ")
      .text(pass ? "PASS" : "FAIL")
      .text(" image=bench board=")
      .text(bsp::kName)
      .text(" steps=")
      .u(g_steps)
      .text(" passes=")
      .u(kPassCount)
      .text(" cycle_timer_hz=")
      .u(bsp::kCycleTimerClockHz)
      .text(" read_overhead=")
      .u(g_overhead)
      .text(" nop1000=")
      .u(nops)
      .text(" chain_mismatch=")
      .u(g_chain_mismatch)
      .text(" parts_mismatch=")
      .u(g_parts_mismatch)
      .text(" estimator_mismatch=")
      .u(g_estimator_mismatch)
      .text(" input_mismatch=")
      .u(input_mismatch)
      .text(" mode=")
      .text(armed ? "armed" : "not-armed")
      .text(" chain_max=")
      .u(g_cost[kChain].max)
      .text(" chain_target=")
      .u(kChainTargetInstructions)
      .text(" within_target=")
      .text(within_target ? "yes" : "no")
      .text(" estimator_mean=")
      .u(g_cost[kEstimator].mean())
      .text(" estimator_target=")
      .u(kEstimatorTargetInstructions)
      .text(" estimator_within_target=")
      .text(estimator_within_target ? "yes" : "no")
      .text(" clock=")
      .text(hal::stm32::clockStatusName(clock_status));
  print(line.view());
  finish(pass);
}
