#include "amflow/arm/arm_jacobian.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "amflow/math/rotation.hpp"

namespace amflow::arm {

WholeBodyKinematics::WholeBodyKinematics(const ArmDescription& arm) : dof_(arm.dof()) {
  if (dof_ > kMaxJacobianDof) {
    throw std::invalid_argument("WholeBodyKinematics: arm has " + std::to_string(dof_) +
                                " joints, at most " + std::to_string(kMaxJacobianDof) +
                                " are supported");
  }
  mount_ = offset_transform(arm.mount_xyz, arm.mount_rpy);
  for (int i = 0; i < dof_; ++i) {
    const Joint& j = arm.joints[static_cast<std::size_t>(i)];
    joint_offset_[static_cast<std::size_t>(i)] = offset_transform(j.origin_xyz, j.origin_rpy);
    axis_[static_cast<std::size_t>(i)] = j.axis.normalized();
  }
  ee_offset_ = offset_transform(arm.ee_xyz, arm.ee_rpy);
}

void WholeBodyKinematics::evaluate(const Eigen::Vector3d& p, const Eigen::Vector3d& eta,
                                   const double* q, WholeBodyFkDerivatives* out) const {
  const Eigen::Matrix3d R_wb = math::euler_zyx_to_rotation(eta);
  // Joint axes and origins in the world frame, collected on the way out.
  std::array<Eigen::Vector3d, kMaxJacobianDof> z_w;
  std::array<Eigen::Vector3d, kMaxJacobianDof> o_w;
  Eigen::Matrix3d R = R_wb * mount_.linear();
  Eigen::Vector3d t = p + R_wb * mount_.translation();
  for (int i = 0; i < dof_; ++i) {
    const auto iu = static_cast<std::size_t>(i);
    t += R * joint_offset_[iu].translation();
    R = R * joint_offset_[iu].linear();
    z_w[iu] = R * axis_[iu];
    o_w[iu] = t;
    R = R * Eigen::AngleAxisd(q[i], axis_[iu]).toRotationMatrix();
  }
  out->position = t + R * ee_offset_.translation();
  out->rotation = R * ee_offset_.linear();

  const int n = 6 + dof_;
  out->d_position.resize(3, n);
  out->d_rotation.resize(3, n);
  out->d_position.leftCols<3>().setIdentity();
  out->d_rotation.leftCols<3>().setZero();
  const Eigen::Matrix3d E = euler_zyx_rates_to_world(eta);
  const Eigen::Vector3d r_be = out->position - p;
  for (int c = 0; c < 3; ++c) {
    out->d_rotation.col(3 + c) = E.col(c);
    out->d_position.col(3 + c) = E.col(c).cross(r_be);
  }
  for (int i = 0; i < dof_; ++i) {
    const auto iu = static_cast<std::size_t>(i);
    out->d_rotation.col(6 + i) = z_w[iu];
    out->d_position.col(6 + i) = z_w[iu].cross(out->position - o_w[iu]);
  }
}

Eigen::Matrix3d euler_zyx_rates_to_world(const Eigen::Vector3d& eta) {
  const double cp = std::cos(eta.y()), sp = std::sin(eta.y());
  const double cy = std::cos(eta.z()), sy = std::sin(eta.z());
  Eigen::Matrix3d E;
  E << cy * cp, -sy, 0.0,  //
      sy * cp, cy, 0.0,    //
      -sp, 0.0, 1.0;
  return E;
}

Eigen::Matrix3d so3_right_jacobian_inverse(const Eigen::Vector3d& phi) {
  const double th = phi.norm();
  const Eigen::Matrix3d W = math::skew(phi);
  // Coefficient of W^2: 1/th^2 - (1 + cos th) / (2 th sin th); series below 1e-4.
  double c;
  if (th < 1e-4) {
    c = 1.0 / 12.0 + th * th / 720.0;
  } else {
    c = 1.0 / (th * th) - (1.0 + std::cos(th)) / (2.0 * th * std::sin(th));
  }
  return Eigen::Matrix3d::Identity() + 0.5 * W + c * W * W;
}

Eigen::Vector3d orientation_residual(const Eigen::Matrix3d& R_des, const Eigen::Matrix3d& R,
                                     Eigen::Matrix3d* d_world) {
  const Eigen::Vector3d e = math::so3_log(R_des.transpose() * R);
  if (d_world != nullptr) *d_world = so3_right_jacobian_inverse(e) * R.transpose();
  return e;
}

}  // namespace amflow::arm
