#include "funnelfc/sim/plant.hpp"

#include <algorithm>
#include <cmath>

namespace funnelfc::sim {

Plant::Plant(const PlantParams& params, const PlantState& initial) : params_(params), state_(initial) {
  state_.rotor_speed = clampSpeeds(state_.rotor_speed);
}

RotorArray Plant::clampSpeeds(const RotorArray& omega) const {
  RotorArray out{};
  for (int i = 0; i < kRotors; ++i) {
    out[i] = std::clamp(omega[i], params_.omega_min, params_.omega_max);
  }
  return out;
}

RotorWrench Plant::rotorWrench(const RotorArray& omega, const RotorArray& efficiency) const {
  RotorWrench out{};
  for (int i = 0; i < kRotors; ++i) {
    out.thrust_n[i] = efficiency[i] * params_.thrust_coeff * omega[i] * omega[i];
  }
  const RotorArray& t = out.thrust_n;
  const double d = params_.arm_m;
  const double kappa = params_.drag_torque_coeff / params_.thrust_coeff;
  out.wrench << t[0] + t[1] + t[2] + t[3], d * (t[3] - t[1]), d * (t[2] - t[0]),
      kappa * (-t[0] + t[1] - t[2] + t[3]);
  return out;
}

Plant::Vector Plant::pack(const PlantState& s) {
  Vector x;
  x << s.position, s.velocity, s.attitude, s.attitude_rate, s.rotor_speed[0], s.rotor_speed[1], s.rotor_speed[2],
      s.rotor_speed[3];
  return x;
}

PlantState Plant::unpack(const Vector& x) {
  PlantState s;
  s.position = x.segment<3>(0);
  s.velocity = x.segment<3>(3);
  s.attitude = x.segment<3>(6);
  s.attitude_rate = x.segment<3>(9);
  for (int i = 0; i < kRotors; ++i) {
    s.rotor_speed[i] = x(12 + i);
  }
  return s;
}

Eigen::Matrix<double, 6, 1> Plant::accelerations(const PlantState& s, const RotorArray& omega_cmd, double t_s,
                                                 const PlantEnvironment& env) const {
  const Vector dx = derivative(pack(s), clampSpeeds(omega_cmd), t_s, env);
  Eigen::Matrix<double, 6, 1> a;
  a << dx.segment<3>(3), dx.segment<3>(9);
  return a;
}

Plant::Vector Plant::derivative(const Vector& x, const RotorArray& omega_cmd, double t_s,
                                const PlantEnvironment& env) const {
  const PlantParams& p = params_;
  RotorArray omega{};
  RotorArray omega_dot{};
  if (p.motor_time_constant_s > 0.0) {
    for (int i = 0; i < kRotors; ++i) {
      omega[i] = std::clamp(x(12 + i), p.omega_min, p.omega_max);
      omega_dot[i] = (omega_cmd[i] - x(12 + i)) / p.motor_time_constant_s;
    }
  } else {
    omega = omega_cmd;  // already clamped by step()
  }
  const RotorArray efficiency = env.efficiency ? env.efficiency(t_s) : RotorArray{1.0, 1.0, 1.0, 1.0};
  const Eigen::Vector4d u = rotorWrench(omega, efficiency).wrench;
  const DisturbanceVector d = env.disturbance ? env.disturbance(t_s) : DisturbanceVector::Zero();

  const double phi = x(6);
  const double theta = x(7);
  const double psi = x(8);
  const double sphi = std::sin(phi);
  const double cphi = std::cos(phi);
  const double sth = std::sin(theta);
  const double cth = std::cos(theta);
  const double spsi = std::sin(psi);
  const double cpsi = std::cos(psi);
  const Eigen::Vector3d rate = x.segment<3>(9);
  const Eigen::Vector3d& in = p.inertia;
  const double thrust_acc = u(0) / p.mass_kg;

  Vector dx;
  dx.segment<3>(0) = x.segment<3>(3);
  dx(3) = thrust_acc * (cphi * sth * cpsi + sphi * spsi) - p.linear_drag.x() / p.mass_kg * x(3) + d(0);  // (1)
  dx(4) = thrust_acc * (cphi * sth * spsi - sphi * cpsi) - p.linear_drag.y() / p.mass_kg * x(4) + d(1);  // (2)
  dx(5) = thrust_acc * cphi * cth - p.gravity - p.linear_drag.z() / p.mass_kg * x(5) + d(2);             // (3)
  dx.segment<3>(6) = rate;
  dx(9) = u(1) / in.x() + rate.y() * rate.z() * (in.y() - in.z()) / in.x() -
          p.angular_drag.x() / in.x() * rate.x() + d(3);  // (4)
  dx(10) = u(2) / in.y() + rate.x() * rate.z() * (in.z() - in.x()) / in.y() -
           p.angular_drag.y() / in.y() * rate.y() + d(4);  // (5)
  dx(11) = u(3) / in.z() + rate.x() * rate.y() * (in.x() - in.y()) / in.z() -
           p.angular_drag.z() / in.z() * rate.z() + d(5);  // (6)
  for (int i = 0; i < kRotors; ++i) {
    dx(12 + i) = omega_dot[i];
  }
  return dx;
}

void Plant::step(const RotorArray& omega_cmd, double t_s, double dt_s, int substeps, const PlantEnvironment& env) {
  const RotorArray cmd = clampSpeeds(omega_cmd);
  const double h = dt_s / substeps;
  Vector x = pack(state_);
  for (int k = 0; k < substeps; ++k) {
    const double t = t_s + k * h;
    const Vector k1 = derivative(x, cmd, t, env);
    const Vector k2 = derivative(x + 0.5 * h * k1, cmd, t + 0.5 * h, env);
    const Vector k3 = derivative(x + 0.5 * h * k2, cmd, t + 0.5 * h, env);
    const Vector k4 = derivative(x + h * k3, cmd, t + h, env);
    x += (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
  state_ = unpack(x);
  if (params_.motor_time_constant_s <= 0.0) {
    state_.rotor_speed = cmd;
  }
}

}  // namespace funnelfc::sim
