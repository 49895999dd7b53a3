#include "amflow/policy/representation.hpp"

#include <algorithm>

#include "amflow/math/rotation.hpp"

namespace amflow::policy {
namespace {
Eigen::Isometry3d pose_of(const float* pos, const float* rot6d) {
  Eigen::Matrix<double, 6, 1> r;
  for (int k = 0; k < 6; ++k) r(k) = rot6d[k];
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = math::rot6d_to_rotation(r);
  T.translation() = Eigen::Vector3d(pos[0], pos[1], pos[2]);
  return T;
}
}  // namespace

void relative_row(const Eigen::Isometry3d& current, const Eigen::Isometry3d& pose,
                  double gripper_width, float* out10) {
  const RelativePose9 r = to_relative(current, pose);
  for (int k = 0; k < 9; ++k) out10[k] = static_cast<float>(r(k));
  out10[9] = static_cast<float>(gripper_width);
}

Eigen::Isometry3d absolute_pose(const Eigen::Isometry3d& current, const float* row10,
                                double* gripper_width) {
  RelativePose9 r;
  for (int k = 0; k < 9; ++k) r(k) = row10[k];
  if (gripper_width) *gripper_width = row10[9];
  return from_relative(current, r);
}

Eigen::Isometry3d demo_obs_pose(const Demo& d, std::size_t i) {
  return pose_of(&d.eef_pos[3 * i], &d.eef_rot6d[6 * i]);
}

Eigen::Isometry3d demo_action_pose(const Demo& d, std::size_t i) {
  const float* a = &d.actions[static_cast<std::size_t>(kActionDim) * i];
  return pose_of(a, a + 3);
}

void make_sample(const Demo& d, std::size_t i, int obs_horizon, int horizon, float* obs_rows,
                 float* action_rows, std::size_t* frames) {
  const std::size_t T = d.size();
  const Eigen::Isometry3d current = demo_obs_pose(d, i);
  for (int j = 0; j < obs_horizon; ++j) {
    const std::ptrdiff_t idx = static_cast<std::ptrdiff_t>(i) - (obs_horizon - 1) + j;
    const std::size_t k = static_cast<std::size_t>(std::max<std::ptrdiff_t>(idx, 0));
    relative_row(current, demo_obs_pose(d, k), d.gripper_width[k], obs_rows + kPoseRowDim * j);
    frames[j] = k;
  }
  for (int j = 0; j < horizon; ++j) {
    const std::size_t k = std::min(i + static_cast<std::size_t>(j), T - 1);
    relative_row(current, demo_action_pose(d, k),
                 d.actions[static_cast<std::size_t>(kActionDim) * k + 9],
                 action_rows + kPoseRowDim * j);
  }
}

}  // namespace amflow::policy
