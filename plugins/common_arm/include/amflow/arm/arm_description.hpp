#pragma once
/// @file
/// The one description of the 4-DoF serial arm and its mount on the base,
/// shared by the simulator (which builds its MJCF arm from it), the
/// whole-body MPC and the IK controller. Change the arm here, nowhere else.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

namespace amflow::arm {

/// One revolute joint: a fixed transform from the previous frame, then a
/// rotation by q about `axis` (expressed in the joint frame).
struct Joint {
  std::string name;
  Eigen::Vector3d origin_xyz = Eigen::Vector3d::Zero();  ///< m, in the parent frame
  Eigen::Vector3d origin_rpy = Eigen::Vector3d::Zero();  ///< rad, ZYX (roll, pitch, yaw)
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();       ///< unit vector, joint frame
  double lower = -M_PI;                                  ///< rad
  double upper = M_PI;                                   ///< rad
  double max_velocity = 3.0;                             ///< rad/s (servo)
  double max_torque = 3.0;                               ///< N m (servo stall)
  /// Link that moves with this joint (for the simulator's inertia).
  double link_mass = 0.1;                              ///< kg
  Eigen::Vector3d link_com = Eigen::Vector3d::Zero();  ///< m, joint frame
  double link_radius = 0.015;                          ///< m, capsule radius for collision/visuals
};

/// The arm: where it is mounted on the base, its joints from base to tip, and
/// the end-effector (gripper centre) frame after the last joint.
struct ArmDescription {
  /// Base (body) frame → arm mount frame. Body frame: x forward, y left, z up.
  Eigen::Vector3d mount_xyz = Eigen::Vector3d::Zero();
  Eigen::Vector3d mount_rpy = Eigen::Vector3d::Zero();
  std::vector<Joint> joints;
  /// Last joint frame → end-effector frame. EE frame: x along the tool
  /// (the stick's axis, pointing away from the arm), z up at q = 0.
  Eigen::Vector3d ee_xyz = Eigen::Vector3d::Zero();
  Eigen::Vector3d ee_rpy = Eigen::Vector3d::Zero();
  /// Nominal ("preferred") configuration q0, rad.
  std::vector<double> q_nominal;
  /// First-order servo time constant 1/k_q of the paper's q' = k_q (q_ref - q), s.
  double servo_time_constant = 0.08;

  int dof() const { return static_cast<int>(joints.size()); }
  /// Sum of the link lengths from the first joint to the EE: the paper's
  /// L_arm used to normalise the EE error.
  double reach() const;
};

/// The aerial manipulator's arm (see docs/simulation.md for the reasoning
/// behind each number).
const ArmDescription& default_arm();

/// Transform of a fixed offset (xyz, ZYX rpy).
Eigen::Isometry3d offset_transform(const Eigen::Vector3d& xyz, const Eigen::Vector3d& rpy);

/// Base (body) frame → EE frame at configuration q (q.size() == dof()).
Eigen::Isometry3d forward_kinematics(const ArmDescription& arm, const double* q);

/// Whole-body FK (paper eq. whole_body_fk): world → EE from the base position
/// p (world, m), ZYX Euler angles eta (rad) and joints q.
Eigen::Isometry3d whole_body_fk(const ArmDescription& arm, const Eigen::Vector3d& p,
                                const Eigen::Vector3d& eta, const double* q);

}  // namespace amflow::arm
