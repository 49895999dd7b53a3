#include <gtest/gtest.h>

#include "amflow/math/rotation.hpp"
#include "amflow/policy/relative_pose.hpp"

using namespace amflow;

TEST(RelativePose, RoundTripsAndIsIdentityAtTheCurrentPose) {
  Eigen::Isometry3d cur = Eigen::Isometry3d::Identity(), p = Eigen::Isometry3d::Identity();
  cur.linear() = math::euler_zyx_to_rotation({0.1, -0.2, 1.0});
  cur.translation() = Eigen::Vector3d(1, 2, 1.3);
  p.linear() = math::euler_zyx_to_rotation({0.0, 0.3, 1.2});
  p.translation() = Eigen::Vector3d(1.2, 1.9, 1.35);
  const auto rel = policy::to_relative(cur, p);
  EXPECT_TRUE(policy::from_relative(cur, rel).isApprox(p, 1e-12));
  const auto self = policy::to_relative(cur, cur);
  EXPECT_TRUE(self.head<3>().isZero(1e-12));
  EXPECT_TRUE(math::rot6d_to_rotation(self.tail<6>()).isApprox(Eigen::Matrix3d::Identity(), 1e-12));
  // The relative position is expressed in the current EE frame.
  EXPECT_TRUE(rel.head<3>().isApprox(
      cur.linear().transpose() * (p.translation() - cur.translation()), 1e-12));
}
