#pragma once
/// @file
/// The whole control chain: position loop → thrust and attitude reference → command filter → attitude loop
/// → mixer. Pure math: values in, values and a caller-owned status out.

#include <Eigen/Core>
#include <array>
#include <cstdint>

#include "funnelfc/control/attitude_reference.hpp"
#include "funnelfc/control/channel_law.hpp"
#include "funnelfc/control/command_filter.hpp"
#include "funnelfc/control/mixer.hpp"
#include "funnelfc/control/pid_cascade.hpp"
#include "funnelfc/control/trajectory.hpp"
#include "funnelfc/control/vehicle.hpp"

namespace funnelfc::control {

/// Which law flies the vehicle (vehicle file: `[controller] kind`). Every kind shares the task, the HAL, the
/// mixer and the estimator, and reports the same funnels (monitored where the law does not use them).
enum class ControllerKind : std::uint8_t {
  PpcNftsmc,   ///< "ppc_nftsmc": prescribed-performance funnels + NFTSMC on the transformed error (the paper)
  Nftsmc,      ///< "nftsmc": the same sliding-mode law on the error itself, no funnel transform
  PidCascade,  ///< "pid_cascade": the PX4 multicopter cascade (position P, velocity PID, attitude P, rate PID)
};
inline constexpr ControllerKind kLastControllerKind = ControllerKind::PidCascade;

/// The vehicle-file name of @p kind ("ppc_nftsmc", "nftsmc", "pid_cascade").
[[nodiscard]] const char* controllerKindName(ControllerKind kind);

/// Everything the chain needs; loaded from a board configuration.
struct ControllerConfig {
  ControllerKind kind = ControllerKind::PpcNftsmc;
  VehicleModel vehicle{};
  MixerConfig mixer{};
  ControlLimits limits{};
  std::array<ChannelGains, kChannelCount> gains{};
  ChannelSettings settings{};
  float filter_natural_frequency = 40.0F;  ///< ω_n of the roll/pitch command filter [rad/s]
  float filter_damping = 0.9F;             ///< ζ
  /// Gains of kind PidCascade (vehicle file: [pid_cascade]); PX4's defaults converted to the default vehicle.
  PidCascadeGains pid = px4DefaultGains(VehicleModel{}, ControlLimits{});
  /// Kinds PpcNftsmc and Nftsmc: the roll/pitch reference tilts the thrust toward the commanded acceleration
  /// about the measured heading ψ instead of the desired ψ_d (eqs. 8-9 use ψ_d). With ψ far from ψ_d (a yaw the
  /// torque limit cannot hold) the paper's tilt points the thrust the wrong way; the measured one does not.
  /// Vehicle file: `[controller] measured_heading` (false, the paper's, unless set; the robust variant sets it).
  bool measured_heading = false;
  /// Kinds PpcNftsmc and Nftsmc, per channel: integral action and adaptive K (ChannelAdaptation). All zero, the
  /// default, is the paper's law. Vehicle file: `bias_rate`, `k_rate`, `k_leak` in [gains.<channel>].
  std::array<ChannelAdaptation, kChannelCount> adaptation{};
  /// Kinds PpcNftsmc and Nftsmc: yaw given up. A yaw error beyond this [rad] moves the yaw reference to the measured
  /// heading, so that the law brakes the spin instead of chasing ψ_d round the circle (past ±π the wrapped error
  /// changes sign and the torque with it); the reference then returns to ψ_d at yaw_return_rad_s. And yaw yields to
  /// lift: while the vertical command is held at its upper limit, the yaw torque limit shrinks to kYawYieldFloor of
  /// torque_max and grows back once it is not (kYawYieldTimeS, kYawRegainTimeS), because a yaw torque moves thrust
  /// between rotors whose real efficiencies the mixer does not know. 0 (the default, the paper's) is off for both.
  /// Vehicle file: `[controller] yaw_rebase_rad`, `yaw_return_rad_s`.
  float yaw_rebase_rad = 0.0F;
  float yaw_return_rad_s = 0.1F;
};

/// Yaw given up (ControllerConfig::yaw_rebase_rad), yielding to lift: the share of torque_max[yaw] the yaw torque
/// limit falls to while the vertical command is held at its upper limit (a yaw left with no torque at all spins up
/// under the disturbance until roll and pitch are lost: docs/design.md), and its rates of change: it falls at
/// 1/kYawYieldTimeS (torque_max to nothing in that time) and grows back at 1/kYawRegainTimeS [1/s].
inline constexpr float kYawYieldFloor = 0.5F;
inline constexpr float kYawYieldTimeS = 0.25F;
inline constexpr float kYawRegainTimeS = 2.0F;

/// The limits the chain flies with: @p config's limits, or with ControlLimits::accel_from_thrust the vertical one
/// (1 − reserve)·T̂/m − g and the horizontal ones at most √(((1 − reserve)·T̂/m)² − g²), T̂ = Σ ρ̂ᵢ·b·Ω_max² the
/// thrust the believed rotors give. A margin of no more than 0.1 m/s² keeps accel_max (validation refuses it).
[[nodiscard]] ControlLimits flownLimits(const ControllerConfig& config);

/// The output limit of channel @p c in channel units: accel_max for a position channel, torque_max/I for an
/// attitude channel (what the learned load and gain of ChannelAdaptation are bounded by).
[[nodiscard]] float channelAuthority(const ControlLimits& limits, const VehicleModel& vehicle, Channel c);

/// The chain's outputs on one period.
struct ChainOutput {
  Eigen::Vector3f accel_cmd{0.0F, 0.0F, 0.0F};     ///< U1x, U1y, U1z after limits [m/s²]
  Eigen::Vector4f wrench{0.0F, 0.0F, 0.0F, 0.0F};  ///< U1 [N], U2, U3, U4 [N·m] requested of the mixer
  MixerOutput mixer{};
};

/// Caller-owned status of one period, for telemetry.
struct ChainStatus {
  std::array<ChannelStatus, kChannelCount> channels{};
  std::array<float, kChannelCount> reference{};  ///< x_d, y_d, z_d [m], φ_d, θ_d (filtered), ψ_d [rad]
  std::uint32_t funnel_events = 0;               ///< sum over channels since start
  bool tilt_limited = false;
  bool output_limited = false;  ///< a virtual acceleration or torque hit its limit
};

/// Why the chain could not start.
struct ChainStartResult {
  StartResult result = StartResult::Ok;
  Channel channel = kX;  ///< the first channel that refused
  float error = 0.0F;    ///< its initial error
};

/// The position and attitude loops of ControllerConfig::kind with the mixer. Every kind reports the six
/// channels' funnels: the PPC-NFTSMC law flies on them, the others are monitored by them (ChannelLaw::monitor).
class ControlChain {
 public:
  void configure(const ControllerConfig& config);

  /// Starts all funnels at @p t_s from @p state and @p trajectory; checks δ0 > |e(0)| on all six channels.
  /// With FunnelStart::Restart (in flight, after the reference changed) every funnel whose δ0 the error reaches is
  /// widened (δ0 = 1.2·|e|) instead of refused, and funnel-event counts are kept: it fails only on a
  /// non-finite error.
  [[nodiscard]] ChainStartResult start(float t_s, const VehicleState& state, const Trajectory& trajectory,
                                       FunnelStart how = FunnelStart::Arming);

  /// One period of @p dt_s at time @p t_s. With @p position_due false the position loop is skipped and its
  /// last outputs (virtual accelerations and the position channels' status) are held: the loop can run at a
  /// divided rate while the attitude loop and the mixer run every period.
  void update(float t_s, float dt_s, const VehicleState& state, const Trajectory& trajectory, ChainOutput& out,
              ChainStatus& status, bool position_due = true);

  [[nodiscard]] const ControllerConfig& config() const { return config_; }

 private:
  struct PositionResult {
    Eigen::Vector3f accel_cmd;
    bool limited;
  };
  PositionResult positionLoop(float t_s, const VehicleState& state, const Trajectory& trajectory, ChainStatus& status);
  Eigen::Vector3f attitudeLoop(float t_s, const VehicleState& state, const std::array<AxisReference, 3>& ref,
                               ChainStatus& status, bool& limited);
  /// Channel @p c's command clamped to @p limit; records the clamp for the next period's anti-windup.
  float limitChannel(Channel c, float u, float limit, bool& limited);
  /// Kind PidCascade: the cascade's outputs, the funnels monitoring its errors.
  void updatePid(float t_s, float dt_s, const VehicleState& state, const Trajectory& trajectory, ChainOutput& out,
                 ChainStatus& status, bool position_due);
  /// @p yaw with the yaw reference's shift (ControllerConfig::yaw_rebase_rad) applied and advanced by @p dt_s.
  [[nodiscard]] AxisReference shiftedYaw(AxisReference yaw, const VehicleState& state, float dt_s);
  /// Advances the share of the yaw torque limit flown by @p dt_s: down while @p lift_short, up otherwise.
  void yieldYaw(bool lift_short, float dt_s);
  /// The heading the thrust is tilted about: the measured ψ (ControllerConfig::measured_heading) or @p yaw_ref.
  [[nodiscard]] float heading(const VehicleState& state, float yaw_ref) const {
    return config_.measured_heading ? state.attitude.z() : yaw_ref;
  }
  /// The attitude setpoint the cascade starts from (φ_d, θ_d, ψ_d); leaves it reset at @p t_s.
  std::array<float, 3> startPid(float t_s, const VehicleState& state, const Trajectory& trajectory);

  ControllerConfig config_{};
  std::array<ChannelLaw, kChannelCount> laws_{};
  std::array<CommandFilter, 2> filters_{};  // roll, pitch
  Mixer mixer_{};
  TrajectorySampler reference_{};  // the trajectory at every period, sin/cos stepped (kinds PpcNftsmc, Nftsmc)
  PidCascade pid_{};
  bool mixer_saturated_ = false;  // the last period's mix was limited: the cascade's rate integrators freeze
  std::array<bool, kChannelCount> limited_{};  // the channel's last command was clamped: it learns nothing
  ControlLimits limits_{};                     // flownLimits(config_)
  float yaw_offset_ = 0.0F;                    // the yaw reference's shift from ψ_d after yaw was given up [rad]
  float yaw_authority_ = 1.0F;                 // the share of torque_max[yaw] flown (yaw yielding to lift)
  PositionResult held_position_{Eigen::Vector3f::Zero(), false};  // last position-loop result
  // Ratios of the model that every period uses, computed by configure().
  float tan_tilt_max_ = 0.5F;
  Eigen::Vector3f drag_per_mass_{0.0F, 0.0F, 0.0F};  // c/m
  Eigen::Vector3f gyro_coupling_{0.0F, 0.0F, 0.0F};  // (Iyy − Izz)/Ixx, (Izz − Ixx)/Iyy, (Ixx − Iyy)/Izz
  Eigen::Vector3f angular_drag_per_inertia_{0.0F, 0.0F, 0.0F};  // c/I
};

/// Wraps an angle to (−π, π] [rad].
[[nodiscard]] float wrapAngle(float angle_rad);

}  // namespace funnelfc::control
