#pragma once
/// @file
/// Second-order command filter: smooth value, rate and acceleration of a raw reference.

namespace funnelfc::control {

/// Filtered value with its first two derivatives.
struct FilteredCommand {
  float value = 0.0F;  ///< [unit]
  float rate = 0.0F;   ///< [unit/s]
  float accel = 0.0F;  ///< [unit/s²]
};

/// ẍ = ω_n²(r − x) − 2ζω_n·ẋ, integrated semi-implicitly (rate first, then value): the attitude channels get
/// φ_d, φ̇_d, φ̈_d without differentiating the raw command.
class CommandFilter {
 public:
  /// @param natural_frequency ω_n [rad/s] > 0;  @param damping ζ > 0.
  void configure(float natural_frequency, float damping);
  /// Puts the filter at rest on @p value.
  void reset(float value);
  /// Advances by @p dt_s [s] towards @p input and returns the new state.
  FilteredCommand update(float input, float dt_s);
  [[nodiscard]] const FilteredCommand& state() const { return state_; }

 private:
  float omega2_ = 1.0F;
  float two_zeta_omega_ = 1.0F;
  FilteredCommand state_{};
};

}  // namespace funnelfc::control
