#include "amflow/control/base_pd.hpp"

#include <cmath>

#include "amflow/math/rotation.hpp"

namespace amflow::control {

namespace {
// Scales v down to norm `limit` (direction kept); returns whether it did.
bool saturate(Eigen::Vector3d& v, double limit) {
  const double n = v.norm();
  if (n <= limit) return false;
  v *= limit / n;
  return true;
}
}  // namespace

LevelPose base_target_for_ee(const Eigen::Isometry3d& base_T_ee0, const Eigen::Vector3d& p_ee_des,
                             const Eigen::Matrix3d& R_ee_des) {
  const Eigen::Matrix3d R_base = R_ee_des * base_T_ee0.linear().transpose();
  LevelPose t;
  t.yaw = std::atan2(R_base(1, 0), R_base(0, 0));
  t.position =
      p_ee_des - Eigen::AngleAxisd(t.yaw, Eigen::Vector3d::UnitZ()) * base_T_ee0.translation();
  return t;
}

BaseWrench BasePd::compute(const msgs::BaseState& s, const Eigen::Vector3d& p_des,
                           const Eigen::Vector3d& v_des, double yaw_des) const {
  BaseWrench w;
  w.f = p_.mass * (p_.kp_position * (p_des - s.p) + p_.kd_position * (v_des - s.v));
  w.force_saturated = saturate(w.f, p_.max_force);
  const Eigen::Matrix3d R = math::euler_zyx_to_rotation(s.eta);
  const Eigen::Matrix3d R_des(Eigen::AngleAxisd(yaw_des, Eigen::Vector3d::UnitZ()));
  w.attitude_error = math::so3_log(R.transpose() * R_des);
  w.tau = p_.inertia.cwiseProduct(p_.kp_attitude * w.attitude_error - p_.kd_attitude * s.omega);
  w.torque_saturated = saturate(w.tau, p_.max_torque);
  return w;
}

}  // namespace amflow::control
