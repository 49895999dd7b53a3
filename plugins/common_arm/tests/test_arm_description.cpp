#include <gtest/gtest.h>

#include "amflow/arm/arm_description.hpp"
#include "amflow/math/rotation.hpp"

using amflow::arm::default_arm;

TEST(ArmDescription, ZeroConfigurationIsStraightForward) {
  const auto& arm = default_arm();
  const double q[4] = {0, 0, 0, 0};
  const auto T = amflow::arm::forward_kinematics(arm, q);
  // Mount (0.20, 0, -0.10), shoulder 0.05 below it, then 0.22 + 0.20 + 0.12 forward.
  EXPECT_NEAR(T.translation().x(), 0.20 + 0.22 + 0.20 + 0.12, 1e-12);
  EXPECT_NEAR(T.translation().y(), 0.0, 1e-12);
  EXPECT_NEAR(T.translation().z(), -0.15, 1e-12);
  EXPECT_TRUE(T.linear().isApprox(Eigen::Matrix3d::Identity(), 1e-12));
  // Link lengths from the first joint: 0.05 (yaw to shoulder) + 0.22 + 0.20 + 0.12.
  EXPECT_NEAR(arm.reach(), 0.59, 1e-12);
}

TEST(ArmDescription, ElbowPitchMatchesPlanarTwoLinkGeometry) {
  // With yaw 0 the three pitch joints form a planar chain in x-z: check the
  // tip against the closed-form planar 3-link position (rotation about +y
  // takes +x towards -z).
  const auto& arm = default_arm();
  const double q[4] = {0.0, 0.4, -0.9, 0.2};
  const auto T = amflow::arm::forward_kinematics(arm, q);
  const double a1 = 0.4, a2 = 0.4 - 0.9, a3 = 0.4 - 0.9 + 0.2;
  const double x = 0.20 + 0.22 * std::cos(a1) + 0.20 * std::cos(a2) + 0.12 * std::cos(a3);
  const double z = -0.15 - 0.22 * std::sin(a1) - 0.20 * std::sin(a2) - 0.12 * std::sin(a3);
  EXPECT_NEAR(T.translation().x(), x, 1e-12);
  EXPECT_NEAR(T.translation().z(), z, 1e-12);
  EXPECT_NEAR(T.translation().y(), 0.0, 1e-12);
}

TEST(ArmDescription, WholeBodyFkComposesBasePose) {
  const auto& arm = default_arm();
  const double q[4] = {0.3, 0.1, -0.2, 0.4};
  const Eigen::Vector3d p(1.0, -2.0, 1.5), eta(0.05, -0.1, 0.7);
  const auto T = amflow::arm::whole_body_fk(arm, p, eta, q);
  const auto Tb = amflow::arm::forward_kinematics(arm, q);
  const Eigen::Matrix3d R = amflow::math::euler_zyx_to_rotation(eta);
  EXPECT_TRUE(T.translation().isApprox(p + R * Tb.translation(), 1e-12));
  EXPECT_TRUE(T.linear().isApprox(R * Tb.linear(), 1e-12));
}
