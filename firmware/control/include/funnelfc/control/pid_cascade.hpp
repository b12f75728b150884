#pragma once
/// @file
/// A PX4-style PID cascade (mc_pos_control, mc_att_control, mc_rate_control) as a baseline to the PPC-NFTSMC
/// chain: position P → velocity PID → thrust vector and attitude setpoint → quaternion attitude P → body-rate
/// PID → torques. Pure math: values in, values out. The conversion of PX4's gains and every limit are in
/// docs/design.md, "The PID cascade baseline".

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstddef>

#include "funnelfc/control/trajectory.hpp"
#include "funnelfc/control/vehicle.hpp"

namespace funnelfc::control {

/// PX4's parameters under their PX4 names and in PX4's units (PX4 v1.14 defaults). The rate loop's gains act on
/// a normalized torque in [−1, 1]; `torque_scale_nm` turns it into N·m. The tilt limit is not here: it is
/// ControlLimits::tilt_max_rad, the one the vehicle flies with. A literal type (constexpr data of an image).
struct PidCascadeGains {
  // Position loop (PositionControl::_positionControl).
  float xy_p = 0.95F;         ///< MPC_XY_P [1/s]
  float z_p = 1.0F;           ///< MPC_Z_P [1/s]
  float xy_vel_max = 12.0F;   ///< MPC_XY_VEL_MAX: |horizontal velocity setpoint| [m/s]
  float z_vel_max_up = 3.0F;  ///< MPC_Z_VEL_MAX_UP [m/s]
  float z_vel_max_dn = 1.5F;  ///< MPC_Z_VEL_MAX_DN [m/s]
  // Velocity loop (PositionControl::_velocityControl); its output is an acceleration [m/s²].
  float xy_vel_p = 1.8F;  ///< MPC_XY_VEL_P_ACC [1/s]
  float xy_vel_i = 0.4F;  ///< MPC_XY_VEL_I_ACC [1/s²]
  float xy_vel_d = 0.2F;  ///< MPC_XY_VEL_D_ACC, on the measured velocity's derivative [-]
  float z_vel_p = 4.0F;   ///< MPC_Z_VEL_P_ACC [1/s]
  float z_vel_i = 2.0F;   ///< MPC_Z_VEL_I_ACC [1/s²]
  float z_vel_d = 0.0F;   ///< MPC_Z_VEL_D_ACC [-]
  /// |velocity integrator| x, y, z [m/s²]; PX4 bounds z by CONSTANTS_ONE_G and x, y not at all (tracking
  /// anti-windup only). The integrator is also bounded by ControlLimits::accel_max.
  Vec3 vel_i_limit{9.80665F, 9.80665F, 9.80665F};
  float vel_d_cutoff_hz = 5.0F;  ///< MPC_VELD_LP: low-pass of the velocity derivative [Hz]
  // Attitude loop (AttitudeControl).
  float roll_p = 6.5F;                          ///< MC_ROLL_P [1/s]
  float pitch_p = 6.5F;                         ///< MC_PITCH_P [1/s]
  float yaw_p = 2.8F;                           ///< MC_YAW_P [1/s]
  float yaw_weight = 0.4F;                      ///< MC_YAW_WEIGHT: yaw's share against roll/pitch, (0, 1] [-]
  Vec3 rate_max_deg_s{220.0F, 220.0F, 200.0F};  ///< MC_ROLLRATE_MAX, MC_PITCHRATE_MAX, MC_YAWRATE_MAX [deg/s]
  // Body-rate loop (RateControl); output normalized torque.
  Vec3 rate_p{0.15F, 0.15F, 0.2F};         ///< MC_ROLLRATE_P, MC_PITCHRATE_P, MC_YAWRATE_P [1/(rad/s)]
  Vec3 rate_i{0.2F, 0.2F, 0.1F};           ///< MC_*RATE_I [1/rad]
  Vec3 rate_d{0.003F, 0.003F, 0.0F};       ///< MC_*RATE_D, on the measured rate's derivative [1/(rad/s²)]
  Vec3 rate_ff{0.0F, 0.0F, 0.0F};          ///< MC_*RATE_FF, on the rate setpoint [1/(rad/s)]
  Vec3 rate_i_limit{0.3F, 0.3F, 0.3F};     ///< MC_RR_INT_LIM, MC_PR_INT_LIM, MC_YR_INT_LIM [-]
  float rate_d_cutoff_hz = 30.0F;          ///< IMU_DGYRO_CUTOFF: low-pass of the rate derivative [Hz]
  Vec3 torque_scale_nm{1.2F, 1.2F, 0.5F};  ///< torque of a normalized output of 1: τ_phys = u_norm·scale [N·m]
};

/// Every field of PidCascadeGains once, in declaration order, with the rule its value meets (a task::ConfigRule
/// name): S(field, rule) for a float, V(field, rule) for a Vec3. The vehicle-file reader, the validator and the
/// fingerprint expand it, so a field added to the struct and not here fails the size check below; the image
/// generator (tools/vehicle_gen.py) reads the fields and their defaults from the struct itself.
#define FUNNELFC_PID_CASCADE_GAINS(S, V) \
  S(xy_p, Positive)                      \
  S(z_p, Positive)                       \
  S(xy_vel_max, Positive)                \
  S(z_vel_max_up, Positive)              \
  S(z_vel_max_dn, Positive)              \
  S(xy_vel_p, NonNegative)               \
  S(xy_vel_i, NonNegative)               \
  S(xy_vel_d, NonNegative)               \
  S(z_vel_p, NonNegative)                \
  S(z_vel_i, NonNegative)                \
  S(z_vel_d, NonNegative)                \
  V(vel_i_limit, NonNegative)            \
  S(vel_d_cutoff_hz, Positive)           \
  S(roll_p, Positive)                    \
  S(pitch_p, Positive)                   \
  S(yaw_p, Positive)                     \
  S(yaw_weight, HalfOpenUnit)            \
  V(rate_max_deg_s, Positive)            \
  V(rate_p, NonNegative)                 \
  V(rate_i, NonNegative)                 \
  V(rate_d, NonNegative)                 \
  V(rate_ff, NonNegative)                \
  V(rate_i_limit, NonNegative)           \
  S(rate_d_cutoff_hz, Positive)          \
  V(torque_scale_nm, Positive)

namespace detail {
/// The bytes of the fields FUNNELFC_PID_CASCADE_GAINS lists.
constexpr std::size_t pidListedBytes() {
  std::size_t n = 0;
#define FUNNELFC_PID_SIZE(field, rule) n += sizeof(PidCascadeGains::field);
  FUNNELFC_PID_CASCADE_GAINS(FUNNELFC_PID_SIZE, FUNNELFC_PID_SIZE)
#undef FUNNELFC_PID_SIZE
  return n;
}
}  // namespace detail
static_assert(sizeof(PidCascadeGains) == detail::pidListedBytes(),
              "FUNNELFC_PID_CASCADE_GAINS lists every field of PidCascadeGains");

/// PX4's default gains for @p vehicle and @p limits: the PX4 values with the normalized torque scaled to the
/// vehicle's torque limit (torque_scale_nm = limits.torque_max) and the velocity integrator bounded by the
/// vehicle's g (PX4's CONSTANTS_ONE_G). Nothing else of PX4 depends on the airframe.
[[nodiscard]] constexpr PidCascadeGains px4DefaultGains(const VehicleModel& vehicle, const ControlLimits& limits) {
  PidCascadeGains gains{};
  gains.torque_scale_nm = limits.torque_max;
  gains.vel_i_limit = {vehicle.gravity, vehicle.gravity, vehicle.gravity};
  return gains;
}

/// The body-rate gains in physical units: K_phys = K_px4 · torque_scale_nm, per axis.
struct PhysicalRateGains {
  Vec3 p_nm_s_per_rad{};   ///< [N·m/(rad/s)]
  Vec3 i_nm_per_rad{};     ///< [N·m/rad]
  Vec3 d_nm_s2_per_rad{};  ///< [N·m/(rad/s²)]
  Vec3 i_limit_nm{};       ///< [N·m]
};

/// @p gains' rate loop in N·m (the table of docs/design.md, "The PID cascade baseline").
[[nodiscard]] constexpr PhysicalRateGains physicalRateGains(const PidCascadeGains& gains) {
  PhysicalRateGains out{};
  for (unsigned i = 0; i < 3; ++i) {
    const float scale = gains.torque_scale_nm[i];
    out.p_nm_s_per_rad[i] = gains.rate_p[i] * scale;
    out.i_nm_per_rad[i] = gains.rate_i[i] * scale;
    out.d_nm_s2_per_rad[i] = gains.rate_d[i] * scale;
    out.i_limit_nm[i] = gains.rate_i_limit[i] * scale;
  }
  return out;
}

/// The cascade's outputs on one period.
struct PidOutput {
  /// U1x, U1y, U1z after every limit: horizontal acceleration and vertical acceleration excluding g [m/s²].
  Eigen::Vector3f accel_cmd{0.0F, 0.0F, 0.0F};
  float thrust_n = 0.0F;                        ///< collective thrust m·|accel_cmd + g·e_z| [N]
  Eigen::Vector3f torque_nm{0.0F, 0.0F, 0.0F};  ///< roll, pitch, yaw body torque after torque_max [N·m]
  std::array<float, 6> reference{};             ///< x_d, y_d, z_d [m], φ_d, θ_d, ψ_d [rad] (setpoint, ZYX)
  bool tilt_limited = false;                    ///< the thrust vector was tilted back to tilt_max_rad
  bool output_limited = false;                  ///< an acceleration, rate-loop output or torque hit its limit
  // Intermediate setpoints, for telemetry and tests.
  Eigen::Vector3f velocity_sp{0.0F, 0.0F, 0.0F};  ///< after the velocity limits [m/s]
  Eigen::Vector3f rate_sp{0.0F, 0.0F, 0.0F};      ///< body-rate setpoint p, q, r after the rate limits [rad/s]
  Eigen::Vector3f body_rate{0.0F, 0.0F, 0.0F};    ///< measured body rates from the Euler rates [rad/s]
  bool velocity_limited = false;                  ///< a velocity setpoint hit MPC_XY_VEL_MAX or MPC_Z_VEL_MAX_*
};

/// A derivative by finite difference through a first-order low-pass. A non-finite sample or time step leaves
/// its state as it was: the next finite sample differentiates against the last finite one, over the time
/// elapsed since.
class FilteredDerivative {
 public:
  /// Forget the history: @p sample is the last one (derivative zero).
  void reset(const Eigen::Vector3f& sample);
  /// Feeds @p sample taken @p dt_s after the previous call; returns the filtered derivative [unit/s].
  Eigen::Vector3f update(const Eigen::Vector3f& sample, float dt_s, float cutoff_hz);
  [[nodiscard]] const Eigen::Vector3f& value() const { return filtered_; }

 private:
  Eigen::Vector3f previous_{0.0F, 0.0F, 0.0F};
  Eigen::Vector3f filtered_{0.0F, 0.0F, 0.0F};
  float elapsed_s_ = 0.0F;
};

/// PX4's multicopter cascade on this chain's vehicle model, limits and state.
class PidCascade {
 public:
  /// Takes @p gains (PX4 units), @p vehicle (mass, g) and @p limits (accelerations, tilt, vertical floor,
  /// torques). Resets the state.
  void configure(const PidCascadeGains& gains, const VehicleModel& vehicle, const ControlLimits& limits);

  /// Integrators zero, derivative history from @p state, and the held acceleration setpoint from one position
  /// pass at @p t_s without integration (so an update with position_due false has something to hold).
  void reset(float t_s, const VehicleState& state, const Trajectory& trajectory);

  /// One period of @p dt_s at time @p t_s. @p mixer_saturated: the mixer limited the previous period's request
  /// (MixerOutput::saturated); it freezes the rate integrators. With @p position_due false the position and
  /// velocity loops are skipped and their last acceleration setpoint is held (divided rate); the next position
  /// pass integrates over the whole time since the last one. Non-finite input gives non-finite output in that
  /// period (the task's failsafe), but no integrator or derivative history ever takes a non-finite value.
  void update(float t_s, float dt_s, const VehicleState& state, const Trajectory& trajectory, bool mixer_saturated,
              PidOutput& out, bool position_due = true);

  [[nodiscard]] const PidCascadeGains& gains() const { return gains_; }
  /// Velocity integrator x, y, z [m/s²].
  [[nodiscard]] const Eigen::Vector3f& velocityIntegrator() const { return vel_int_; }
  /// Body-rate integrator p, q, r, normalized [-].
  [[nodiscard]] const Eigen::Vector3f& rateIntegrator() const { return rate_int_; }

 private:
  struct PositionResult {
    Eigen::Vector3f accel{0.0F, 0.0F, 0.0F};  // produced: after accel_max, floor and tilt [m/s²]
    Eigen::Vector3f velocity_sp{0.0F, 0.0F, 0.0F};
    std::array<float, 3> reference{};
    bool limited = false;
    bool tilt_limited = false;
    bool velocity_limited = false;
  };
  PositionResult positionLoop(float t_s, float dt_s, const VehicleState& state, const Trajectory& trajectory);

  PidCascadeGains gains_{};
  VehicleModel vehicle_{};
  ControlLimits limits_{};
  float tan_tilt_max_ = 0.5F;
  Eigen::Vector3f attitude_p_{6.5F, 6.5F, 7.0F};  // yaw P divided by the yaw weight, as PX4 does
  float yaw_weight_ = 0.4F;
  Eigen::Vector3f rate_max_rad_s_{0.0F, 0.0F, 0.0F};
  Eigen::Vector3f vel_int_{0.0F, 0.0F, 0.0F};
  Eigen::Vector3f rate_int_{0.0F, 0.0F, 0.0F};
  FilteredDerivative velocity_derivative_{};
  FilteredDerivative rate_derivative_{};
  PositionResult held_{};
  float position_elapsed_s_ = 0.0F;  // time since the last position pass
};

/// Body rates p, q, r from ZYX Euler angles φ, θ, ψ and their rates (z up, body x forward, z along thrust):
/// p = φ̇ − ψ̇ sin θ, q = θ̇ cos φ + ψ̇ sin φ cos θ, r = −θ̇ sin φ + ψ̇ cos φ cos θ [rad/s].
[[nodiscard]] Eigen::Vector3f bodyRatesFromEulerRates(const Eigen::Vector3f& attitude,
                                                      const Eigen::Vector3f& attitude_rate);

/// The attitude q = Rz(ψ)·Ry(θ)·Rx(φ) of ZYX Euler angles φ, θ, ψ [rad].
[[nodiscard]] Eigen::Quaternionf quaternionFromEuler(const Eigen::Vector3f& attitude);

/// PX4's ControlMath::bodyzToAttitude in this frame: the attitude whose body z is @p body_z (the thrust
/// direction, need not be unit; zero gives level) and whose heading is @p yaw_rad.
[[nodiscard]] Eigen::Quaternionf bodyzToAttitude(const Eigen::Vector3f& body_z, float yaw_rad);

/// ZYX Euler angles φ, θ, ψ of @p q [rad] (asin's argument clamped).
[[nodiscard]] Eigen::Vector3f eulerFromQuaternion(const Eigen::Quaternionf& q);

}  // namespace funnelfc::control
