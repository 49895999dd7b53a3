#include "amflow/sim/allocation.hpp"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

namespace amflow::sim {

std::array<Rotor, 6> hexarotor_rotors(const HexarotorParams& p) {
  std::array<Rotor, 6> r;
  for (int i = 0; i < 6; ++i) {
    const double psi = i * M_PI / 3.0;
    const Eigen::Vector3d radial(std::cos(psi), std::sin(psi), 0.0);
    const double tilt = (i % 2 == 0 ? 1.0 : -1.0) * p.tilt;
    auto& ri = r[static_cast<std::size_t>(i)];
    ri.position = p.arm_length * radial + Eigen::Vector3d(0, 0, p.rotor_height);
    ri.axis = Eigen::AngleAxisd(tilt, radial) * Eigen::Vector3d::UnitZ();
    ri.spin = (i % 2 == 0) ? 1 : -1;
  }
  return r;
}

Allocation::Allocation(const HexarotorParams& params)
    : params_(params), rotors_(hexarotor_rotors(params)) {
  for (int i = 0; i < 6; ++i) {
    const Rotor& r = rotors_[static_cast<std::size_t>(i)];
    a_.block<3, 1>(0, i) = r.axis;
    a_.block<3, 1>(3, i) = r.position.cross(r.axis) + r.spin * params_.drag_to_thrust * r.axis;
  }
  // Square and full rank by design; the SVD pseudo-inverse stays correct if a
  // design change made it rank deficient (the tests check the rank).
  Eigen::JacobiSVD<Matrix6d> svd(a_, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Vector6d inv_s = Vector6d::Zero();
  const double tol = 1e-9 * svd.singularValues()(0);
  for (int i = 0; i < 6; ++i)
    if (svd.singularValues()(i) > tol) inv_s(i) = 1.0 / svd.singularValues()(i);
  a_pinv_ = svd.matrixV() * inv_s.asDiagonal() * svd.matrixU().transpose();
}

Allocation::Result Allocation::allocate(const Eigen::Vector3d& f_world,
                                        const Eigen::Vector3d& tau_body,
                                        const Eigen::Matrix3d& R_wb, double mass,
                                        const Eigen::Vector3d& com_body, double gravity) const {
  // Gravity acts at the centre of mass: hold its force and its moment about
  // the base origin. The command's force also acts at the centre of mass.
  const Eigen::Vector3d f_g = R_wb.transpose() * Eigen::Vector3d(0, 0, mass * gravity);
  Vector6d w_g;
  w_g << f_g, com_body.cross(f_g);
  const Eigen::Vector3d f_c = R_wb.transpose() * f_world;
  Vector6d w_c;
  w_c << f_c, tau_body + com_body.cross(f_c);
  const Vector6d t_g = a_pinv_ * w_g;
  const Vector6d t_c = a_pinv_ * w_c;

  Result res;
  double s = 1.0;
  for (int i = 0; i < 6; ++i) {
    if (t_c(i) > 0.0)
      s = std::min(s, (params_.thrust_max - t_g(i)) / t_c(i));
    else if (t_c(i) < 0.0)
      s = std::min(s, (params_.thrust_min - t_g(i)) / t_c(i));
  }
  s = std::max(s, 0.0);
  res.scale = s;
  res.saturated = s < 1.0;
  res.thrusts = t_g + s * t_c;
  for (int i = 0; i < 6; ++i) {
    const double c = std::clamp(res.thrusts(i), params_.thrust_min, params_.thrust_max);
    if (c != res.thrusts(i)) res.saturated = true;
    res.thrusts(i) = c;
  }
  return res;
}

const Vector6d& MotorBank::step(const Vector6d& command, double dt) {
  const double a = 1.0 - std::exp(-dt / tau_);
  thrust_ += a * (command - thrust_);
  return thrust_;
}

}  // namespace amflow::sim
