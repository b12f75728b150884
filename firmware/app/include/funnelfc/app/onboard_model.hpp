#pragma once
/// @file
/// The image's test input: a tiny on-target model of the quadrotor (SPEC §2, eqs. (1)–(6), '+' rotors with a
/// per-rotor efficiency), in float with semi-implicit Euler substeps. There is no IMU on an emulated board, so
/// this stands in for the sensors: the control task reads its state through hal::SensorInput and its motor
/// command feeds it back, closing the loop on the target. It is a test fixture, not part of the control chain.

#include <array>
#include <cmath>
#include <cstdint>

#include "funnelfc/control/control_chain.hpp"
#include "funnelfc/hal/concepts.hpp"
#include "funnelfc/hal/sample_sensors.hpp"
#include "funnelfc/hal/types.hpp"

namespace funnelfc::app {

/// State of the model: the SPEC §2 frame (z up), Euler angles and their rates.
struct ModelState {
  std::array<float, 3> position_m{};
  std::array<float, 3> velocity_m_s{};
  std::array<float, 3> attitude_rad{};
  std::array<float, 3> attitude_rate_rad_s{};
};

class OnboardModel {
 public:
  /// The true vehicle is the controller's model (@p c): the test perturbs it only through efficiency().
  void configure(const control::ControllerConfig& c) {
    const control::VehicleModel& v = c.vehicle;
    inv_mass_ = 1.0F / v.mass_kg;
    gravity_ = v.gravity;
    for (int i = 0; i < 3; ++i) {
      const auto u = static_cast<unsigned>(i);
      lin_drag_[u] = v.linear_drag[u] * inv_mass_;
      inv_inertia_[u] = 1.0F / v.inertia[u];
      ang_drag_[u] = v.angular_drag[u] / v.inertia[u];
    }
    const Eigen::Vector3f in = control::toEigen(v.inertia);
    gyro_ = {(in.y() - in.z()) / in.x(), (in.z() - in.x()) / in.y(), (in.x() - in.y()) / in.z()};
    arm_ = c.mixer.arm_m;
    thrust_coeff_ = c.mixer.thrust_coeff;
    kappa_ = c.mixer.drag_torque_coeff / c.mixer.thrust_coeff;
    omega_min_ = c.mixer.omega_min;
    omega_max_ = c.mixer.omega_max;
  }

  void reset(const ModelState& s) { state_ = s; }

  /// True rotor efficiencies ρ_i ∈ [0, 1] from now on (a rotor fault).
  void setEfficiency(const std::array<float, 4>& efficiency) { efficiency_ = efficiency; }

  /// Advances by @p dt_s with rotor speeds @p omega held, in @p substeps steps.
  void step(const std::array<float, 4>& omega, float dt_s, unsigned substeps) {
    std::array<float, 4> t{};
    for (std::size_t i = 0; i < 4; ++i) {
      const float w = omega[i] < omega_min_ ? omega_min_ : (omega[i] > omega_max_ ? omega_max_ : omega[i]);
      t[i] = std::isfinite(w) ? efficiency_[i] * thrust_coeff_ * w * w : 0.0F;
    }
    const float u1 = t[0] + t[1] + t[2] + t[3];
    const std::array<float, 3> torque = {arm_ * (t[3] - t[1]), arm_ * (t[2] - t[0]),
                                         kappa_ * (-t[0] + t[1] - t[2] + t[3])};
    const float h = dt_s / static_cast<float>(substeps);
    for (unsigned k = 0; k < substeps; ++k) {
      std::array<float, 3>& p = state_.position_m;
      std::array<float, 3>& v = state_.velocity_m_s;
      std::array<float, 3>& a = state_.attitude_rad;
      std::array<float, 3>& r = state_.attitude_rate_rad_s;
      const float sphi = std::sin(a[0]);
      const float cphi = std::cos(a[0]);
      const float sth = std::sin(a[1]);
      const float cth = std::cos(a[1]);
      const float spsi = std::sin(a[2]);
      const float cpsi = std::cos(a[2]);
      const float thrust_acc = u1 * inv_mass_;
      const std::array<float, 3> acc = {
          thrust_acc * (cphi * sth * cpsi + sphi * spsi) - lin_drag_[0] * v[0],  // (1)
          thrust_acc * (cphi * sth * spsi - sphi * cpsi) - lin_drag_[1] * v[1],  // (2)
          thrust_acc * cphi * cth - gravity_ - lin_drag_[2] * v[2],              // (3)
      };
      const std::array<float, 3> ang = {
          torque[0] * inv_inertia_[0] + r[1] * r[2] * gyro_[0] - ang_drag_[0] * r[0],  // (4)
          torque[1] * inv_inertia_[1] + r[0] * r[2] * gyro_[1] - ang_drag_[1] * r[1],  // (5)
          torque[2] * inv_inertia_[2] + r[0] * r[1] * gyro_[2] - ang_drag_[2] * r[2],  // (6)
      };
      for (std::size_t i = 0; i < 3; ++i) {
        v[i] += acc[i] * h;  // semi-implicit: velocities first, then positions with the updated velocities
        p[i] += v[i] * h;
        r[i] += ang[i] * h;
        a[i] += r[i] * h;
      }
    }
  }

  [[nodiscard]] const ModelState& state() const { return state_; }

 private:
  ModelState state_{};
  std::array<float, 4> efficiency_{1.0F, 1.0F, 1.0F, 1.0F};
  float inv_mass_ = 1.0F;
  float gravity_ = 9.81F;
  std::array<float, 3> lin_drag_{};
  std::array<float, 3> inv_inertia_{1.0F, 1.0F, 1.0F};
  std::array<float, 3> ang_drag_{};
  std::array<float, 3> gyro_{};
  float arm_ = 0.45F;
  float thrust_coeff_ = 2e-6F;
  float kappa_ = 0.105F;
  float omega_min_ = 0.0F;
  float omega_max_ = 1400.0F;
};

/// Sensor input (hal::SensorInput) backed by the on-board model: the interrupt advances the model, then the
/// task reads the sample.
class ModelSensors {
 public:
  OnboardModel& model() { return model_; }

  /// Advances the model by @p dt_s under @p omega and takes a sample stamped @p now_us.
  void advance(const std::array<float, 4>& omega, float dt_s, std::uint64_t now_us, unsigned substeps = 4) {
    if (dt_s > 0.0F) {
      model_.step(omega, dt_s, substeps);
    }
    const ModelState& s = model_.state();
    hal::SensorSnapshot sample{};
    sample.timestamp_us = now_us;
    sample.position_m = s.position_m;
    sample.velocity_m_s = s.velocity_m_s;
    sample.attitude_rad = s.attitude_rad;
    sample.attitude_rate_rad_s = s.attitude_rate_rad_s;
    latest_.set(sample);
  }

  bool read(hal::SensorSnapshot& out) { return latest_.read(out); }

 private:
  OnboardModel model_{};
  hal::SampleSensors latest_{};
};

static_assert(hal::SensorInput<ModelSensors>);

}  // namespace funnelfc::app
