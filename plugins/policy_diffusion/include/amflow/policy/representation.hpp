#pragma once
/// @file
/// The UMI end-effector-centric observation and action rows of the policy:
/// every pose is expressed relative to the EE pose at the current (latest)
/// observation, as [position (3, m, current EE frame), rot6d (6)], followed
/// by the gripper width (m). 10 numbers per pose, for observations and
/// actions alike.

#include <Eigen/Geometry>
#include <cstddef>

#include "amflow/policy/dataset.hpp"
#include "amflow/policy/relative_pose.hpp"

namespace amflow::policy {

inline constexpr int kPoseRowDim = 10;

/// Row of `pose` (and its gripper width) relative to `current`.
void relative_row(const Eigen::Isometry3d& current, const Eigen::Isometry3d& pose,
                  double gripper_width, float* out10);
/// The absolute pose and width of a relative row (the inverse of relative_row).
Eigen::Isometry3d absolute_pose(const Eigen::Isometry3d& current, const float* row10,
                                double* gripper_width);

/// Absolute world_T_ee of sample i of a demo (observed, or the action).
Eigen::Isometry3d demo_obs_pose(const Demo& d, std::size_t i);
Eigen::Isometry3d demo_action_pose(const Demo& d, std::size_t i);

/// One training sample at index i: observation rows for i - obs_horizon + 1
/// .. i (indices clamped at 0, as at the start of a rollout) and action rows
/// for i .. i + horizon - 1 (clamped at the end: the last pose is held),
/// all relative to the observed pose at i. `frames` gets the demo-local
/// image index of each observation step.
void make_sample(const Demo& d, std::size_t i, int obs_horizon, int horizon, float* obs_rows,
                 float* action_rows, std::size_t* frames);

}  // namespace amflow::policy
