#pragma once
/// @file
/// Plain records that cross the HAL: fixed size, trivially copyable, no pointers.

#include <array>
#include <cstdint>
#include <type_traits>

namespace funnelfc::hal {

inline constexpr std::size_t kMotorCount = 4;
inline constexpr std::size_t kChannelCount = 6;  ///< x, y, z, roll, pitch, yaw

/// One sample of the vehicle state (SPEC §2 frame: x, y horizontal, z up).
struct SensorSnapshot {
  std::uint64_t timestamp_us = 0;                  ///< when the sample was taken [µs]
  std::array<float, 3> position_m{};               ///< x, y, z [m]
  std::array<float, 3> velocity_m_s{};             ///< [m/s]
  std::array<float, 3> attitude_rad{};             ///< φ, θ, ψ [rad]
  std::array<float, 3> attitude_rate_rad_s{};      ///< φ̇, θ̇, ψ̇ [rad/s]
};

/// Motor outputs of one period.
struct MotorCommand {
  std::array<float, kMotorCount> rotor_speed_rad_s{};  ///< Ω_i [rad/s]
  std::array<float, kMotorCount> normalized{};         ///< [0, 1]
};

/// Task mode as reported in telemetry.
enum class TaskMode : std::uint8_t { Idle = 0, Running = 1, Failsafe = 2 };

/// Everything the control task reports on one period.
struct TelemetrySnapshot {
  std::uint64_t timestamp_us = 0;  ///< clock time of the period [µs]
  std::uint32_t step = 0;          ///< periods since start
  float time_s = 0.0F;             ///< controller time since start [s]
  TaskMode mode = TaskMode::Idle;
  std::uint8_t saturated = 0;      ///< the mixer limited this period's request
  std::uint8_t funnel_event_mask = 0;  ///< bit c set: channel c reached its funnel guard this period
  std::uint8_t tilt_limited = 0;
  std::array<float, 3> position_m{};
  std::array<float, 3> velocity_m_s{};
  std::array<float, 3> attitude_rad{};
  std::array<float, kChannelCount> reference{};  ///< x_d, y_d, z_d [m], φ_d, θ_d, ψ_d [rad]
  std::array<float, kChannelCount> error{};      ///< e = v − v_d
  std::array<float, kChannelCount> delta{};      ///< funnel half-width δ
  std::array<float, kChannelCount> xi{};         ///< transformed error ξ
  std::array<float, kChannelCount> surface{};    ///< sliding variable S
  std::array<float, 3> accel_cmd_m_s2{};         ///< U1x, U1y, U1z
  float thrust_n = 0.0F;                         ///< U1 requested
  std::array<float, 3> torque_nm{};              ///< U2, U3, U4 requested
  MotorCommand motors{};
  std::uint32_t funnel_events = 0;               ///< since start, all channels
  std::uint32_t saturated_steps = 0;             ///< since start
  std::uint32_t telemetry_drops = 0;             ///< snapshots the sink refused, since start
};

static_assert(std::is_trivially_copyable_v<SensorSnapshot>);
static_assert(std::is_trivially_copyable_v<MotorCommand>);
static_assert(std::is_trivially_copyable_v<TelemetrySnapshot>);

}  // namespace funnelfc::hal
