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
#include "funnelfc/control/trajectory.hpp"

namespace funnelfc::control {

/// Channel indices, in the order used by every per-channel array.
enum Channel : std::uint8_t { kX = 0, kY, kZ, kRoll, kPitch, kYaw, kChannelCount };

/// A vector of the configuration: plain arrays keep every configuration struct a literal type (constexpr data
/// of a generated image, compile-time validation); the math converts with toEigen().
using Vec3 = std::array<float, 3>;

/// @p v as the Eigen vector the math uses (same bits).
[[nodiscard]] inline Eigen::Vector3f toEigen(const Vec3& v) { return {v[0], v[1], v[2]}; }

/// The controller's model of the vehicle (paper Table 1 plus the project's drag defaults, SPEC §2).
struct VehicleModel {
  float mass_kg = 0.8F;
  float gravity = 9.81F;                   ///< [m/s²]
  Vec3 inertia{0.082F, 0.082F, 0.149F};    ///< Ixx, Iyy, Izz [kg·m²]
  Vec3 linear_drag{0.01F, 0.01F, 0.01F};   ///< c_x, c_y, c_z [N·s/m]
  Vec3 angular_drag{0.01F, 0.01F, 0.01F};  ///< c_φ, c_θ, c_ψ [N·m·s/rad]
};

/// Output limits.
struct ControlLimits {
  Vec3 accel_max{3.0F, 3.0F, 3.0F};   ///< |U1x|, |U1y|, |U1z| [m/s²]
  Vec3 torque_max{1.2F, 1.2F, 0.5F};  ///< |U2|, |U3|, |U4| [N·m]
  float tilt_max_rad = 0.5F;          ///< thrust-vector tilt from vertical [rad]
  float min_vertical_accel = 1.0F;    ///< floor of U1z + g [m/s²]
};

/// Everything the chain needs; loaded from a board configuration.
struct ControllerConfig {
  VehicleModel vehicle{};
  MixerConfig mixer{};
  ControlLimits limits{};
  std::array<ChannelGains, kChannelCount> gains{};
  ChannelSettings settings{};
  float filter_natural_frequency = 40.0F;  ///< ω_n of the roll/pitch command filter [rad/s]
  float filter_damping = 0.9F;             ///< ζ
};

/// Measured vehicle state (SPEC §2 frame: x, y horizontal, z up; Euler angles and their rates).
struct VehicleState {
  Eigen::Vector3f position{0.0F, 0.0F, 0.0F};       ///< [m]
  Eigen::Vector3f velocity{0.0F, 0.0F, 0.0F};       ///< [m/s]
  Eigen::Vector3f attitude{0.0F, 0.0F, 0.0F};       ///< φ, θ, ψ [rad]
  Eigen::Vector3f attitude_rate{0.0F, 0.0F, 0.0F};  ///< φ̇, θ̇, ψ̇ [rad/s]
};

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

/// PPC-NFTSMC position and attitude loops with the mixer.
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

  ControllerConfig config_{};
  std::array<ChannelLaw, kChannelCount> laws_{};
  std::array<CommandFilter, 2> filters_{};  // roll, pitch
  Mixer mixer_{};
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
