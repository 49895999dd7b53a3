#include "amflow/arm/arm_description.hpp"

#include "amflow/math/rotation.hpp"

namespace amflow::arm {

double ArmDescription::reach() const {
  double r = ee_xyz.norm();
  for (std::size_t i = 1; i < joints.size(); ++i) r += joints[i].origin_xyz.norm();
  return r;
}

const ArmDescription& default_arm() {
  // A light 4-DoF arm under the front of the hexarotor: a yaw joint at the
  // mount, then three pitch joints (shoulder, elbow, wrist) so that the tool
  // can reach forward to a wall and tilt up and down. Lengths and masses are
  // those of small servo arms built from Dynamixel XM430-class servos and
  // carbon tubes (about 80 g per link plus the servo), which keeps the arm at
  // roughly 10% of the vehicle mass, as on the paper's platform.
  static const ArmDescription arm = [] {
    ArmDescription a;
    a.mount_xyz = {0.20, 0.0, -0.10};
    const double d2r = M_PI / 180.0;
    Joint j1;
    j1.name = "shoulder_yaw";
    j1.axis = Eigen::Vector3d::UnitZ();
    j1.lower = -90 * d2r;
    j1.upper = 90 * d2r;
    j1.link_mass = 0.12;
    j1.link_com = {0.0, 0.0, -0.025};
    Joint j2;
    j2.name = "shoulder_pitch";
    j2.origin_xyz = {0.0, 0.0, -0.05};
    j2.axis = Eigen::Vector3d::UnitY();
    j2.lower = -90 * d2r;
    j2.upper = 90 * d2r;
    j2.link_mass = 0.15;
    j2.link_com = {0.11, 0.0, 0.0};
    Joint j3;
    j3.name = "elbow_pitch";
    j3.origin_xyz = {0.22, 0.0, 0.0};
    j3.axis = Eigen::Vector3d::UnitY();
    j3.lower = -135 * d2r;
    j3.upper = 135 * d2r;
    j3.link_mass = 0.13;
    j3.link_com = {0.10, 0.0, 0.0};
    Joint j4;
    j4.name = "wrist_pitch";
    j4.origin_xyz = {0.20, 0.0, 0.0};
    j4.axis = Eigen::Vector3d::UnitY();
    j4.lower = -100 * d2r;
    j4.upper = 100 * d2r;
    j4.link_mass = 0.20;  // wrist servo, gripper and camera
    j4.link_com = {0.06, 0.0, 0.0};
    a.joints = {j1, j2, j3, j4};
    a.ee_xyz = {0.12, 0.0, 0.0};
    a.q_nominal = {0.0, 0.3, -0.6, 0.3};
    return a;
  }();
  return arm;
}

Eigen::Isometry3d offset_transform(const Eigen::Vector3d& xyz, const Eigen::Vector3d& rpy) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = math::euler_zyx_to_rotation(rpy);
  T.translation() = xyz;
  return T;
}

Eigen::Isometry3d forward_kinematics(const ArmDescription& arm, const double* q) {
  Eigen::Isometry3d T = offset_transform(arm.mount_xyz, arm.mount_rpy);
  for (int i = 0; i < arm.dof(); ++i) {
    const Joint& j = arm.joints[static_cast<std::size_t>(i)];
    T = T * offset_transform(j.origin_xyz, j.origin_rpy);
    T.rotate(Eigen::AngleAxisd(q[i], j.axis));
  }
  return T * offset_transform(arm.ee_xyz, arm.ee_rpy);
}

Eigen::Isometry3d whole_body_fk(const ArmDescription& arm, const Eigen::Vector3d& p,
                                const Eigen::Vector3d& eta, const double* q) {
  Eigen::Isometry3d T_wb = Eigen::Isometry3d::Identity();
  T_wb.linear() = math::euler_zyx_to_rotation(eta);
  T_wb.translation() = p;
  return T_wb * forward_kinematics(arm, q);
}

}  // namespace amflow::arm
