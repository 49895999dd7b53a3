#pragma once
/// @file
/// The UMI end-effector-centric representation: poses relative to the
/// current EE pose, rotations as 6D (the first two columns of R), so that a
/// policy trained on a handheld gripper drives any embodiment's EE.

#include <Eigen/Geometry>

namespace amflow::policy {

/// 9 numbers: relative position (3, m, in the current EE frame) and rotation 6D (6).
using RelativePose9 = Eigen::Matrix<double, 9, 1>;

/// T_rel = T_current^-1 * T, as [position, rot6d].
RelativePose9 to_relative(const Eigen::Isometry3d& current, const Eigen::Isometry3d& pose);
/// The inverse: T = T_current * T_rel (the rotation re-orthonormalised).
Eigen::Isometry3d from_relative(const Eigen::Isometry3d& current, const RelativePose9& rel);

}  // namespace amflow::policy
