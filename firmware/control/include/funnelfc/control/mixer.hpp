#pragma once
/// @file
/// Mixer: thrust and torques to rotor speeds with a per-rotor efficiency, SPEC §2–§3.

#include <Eigen/Core>
#include <array>
#include <cstdint>

#include "funnelfc/hal/airframe.hpp"

namespace funnelfc::control {

inline constexpr int kRotorCount = static_cast<int>(hal::kRotorCount);  ///< as an Eigen index

/// The '+' airframe: rotor 1 on +x, 2 on −y, 3 on −x, 4 on +y; rotors 1 and 3 turn one way, 2 and 4 the other.
struct MixerConfig {
  float arm_m = 0.45F;                                                ///< d [m]
  float thrust_coeff = 2e-6F;                                         ///< b [N/(rad/s)²]
  float drag_torque_coeff = 2.1e-7F;                                  ///< k [N·m/(rad/s)²]
  float omega_min = 0.0F;                                             ///< [rad/s]
  float omega_max = 1400.0F;                                          ///< [rad/s]
  std::array<float, kRotorCount> efficiency{1.0F, 1.0F, 1.0F, 1.0F};  ///< ρ̂ ∈ (0, 1], the controller's belief
};

/// One mixing result.
struct MixerOutput {
  std::array<float, kRotorCount> rotor_speed_rad_s{};  ///< Ω_i [rad/s]
  std::array<float, kRotorCount> normalized{};         ///< (Ω_i − Ω_min)/(Ω_max − Ω_min) ∈ [0, 1]
  Eigen::Vector4f achieved{0.0F, 0.0F, 0.0F, 0.0F};    ///< (U1, U2, U3, U4) the rotors produce under ρ̂
  float roll_pitch_scale = 1.0F;                       ///< share of the requested roll/pitch torque kept (1 = all)
  float yaw_scale = 1.0F;                              ///< share of the requested yaw torque kept
  bool thrust_clipped = false;                         ///< collective thrust moved to fit the rotor range
  bool saturated = false;                              ///< any of the above limited the request
  bool invalid_input = false;                          ///< the request was not finite; rotors at Ω_min
};

/// Solves U = M·T for the rotor thrusts T_i = ρ̂_i·b·Ω_i², then fits them into the rotor range with the
/// priority roll/pitch first, then thrust, then yaw:
///  1. roll/pitch torques are scaled down (direction kept) only if no collective thrust can hold them;
///  2. the collective thrust is clipped into the range left by roll/pitch;
///  3. yaw gets the largest share of its request that still fits every rotor.
class Mixer {
 public:
  void configure(const MixerConfig& config);
  /// Mixes @p wrench = (U1 [N], U2, U3, U4 [N·m]).
  [[nodiscard]] MixerOutput mix(const Eigen::Vector4f& wrench) const;
  /// The wrench that rotor speeds @p speeds produce with efficiencies @p efficiency (the rotor model of §2).
  [[nodiscard]] Eigen::Vector4f wrenchFromSpeeds(const std::array<float, kRotorCount>& speeds,
                                                 const std::array<float, kRotorCount>& efficiency) const;
  [[nodiscard]] const MixerConfig& config() const { return config_; }

 private:
  MixerConfig config_{};
  Eigen::Matrix4f effectiveness_ = Eigen::Matrix4f::Identity();  // U = M·T
  Eigen::Matrix4f allocation_ = Eigen::Matrix4f::Identity();     // T = M⁻¹·U
  Eigen::Vector4f thrust_min_ = Eigen::Vector4f::Zero();         // per-rotor T range under ρ̂
  Eigen::Vector4f thrust_max_ = Eigen::Vector4f::Zero();
  Eigen::Vector4f inverse_gain_ = Eigen::Vector4f::Ones();   // 1/(ρ̂_i b)
  float inverse_span_ = 0.0F;                                // 1/(Ω_max − Ω_min)
  Eigen::Vector4f request_bound_ = Eigen::Vector4f::Zero();  // largest |U1|..|U4| the rotors can produce
};

}  // namespace funnelfc::control
