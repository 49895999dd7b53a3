#include "amflow/policy/relative_pose.hpp"

#include "amflow/math/rotation.hpp"

namespace amflow::policy {

RelativePose9 to_relative(const Eigen::Isometry3d& current, const Eigen::Isometry3d& pose) {
  const Eigen::Isometry3d rel = current.inverse() * pose;
  RelativePose9 v;
  v << rel.translation(), math::rotation_to_rot6d(rel.linear());
  return v;
}

Eigen::Isometry3d from_relative(const Eigen::Isometry3d& current, const RelativePose9& rel) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = rel.head<3>();
  T.linear() = math::rot6d_to_rotation(rel.tail<6>());
  return current * T;
}

}  // namespace amflow::policy
