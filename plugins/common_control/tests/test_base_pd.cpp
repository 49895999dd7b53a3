// Base target placement (checked with the arm's FK) and the PD laws against
// hand-computed wrenches.
#include <gtest/gtest.h>

#include <cmath>

#include "amflow/arm/arm_description.hpp"
#include "amflow/control/base_pd.hpp"
#include "amflow/math/rotation.hpp"

using namespace amflow;

namespace {
const arm::ArmDescription& kArm = arm::default_arm();
}

TEST(BaseTarget, PutsTheNominalArmsEeOnTheTarget) {
  const Eigen::Isometry3d T0 = arm::forward_kinematics(kArm, kArm.q_nominal.data());
  for (double yaw : {0.0, 0.7, -2.5, 3.1}) {
    const Eigen::Vector3d p_des(1.2, -0.4, 1.3);
    const Eigen::Matrix3d R_des =
        Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() * T0.linear();
    const control::LevelPose b = control::base_target_for_ee(T0, p_des, R_des);
    EXPECT_NEAR(math::wrap_angle(b.yaw - yaw), 0.0, 1e-12);
    const Eigen::Isometry3d T =
        arm::whole_body_fk(kArm, b.position, Eigen::Vector3d(0, 0, b.yaw), kArm.q_nominal.data());
    EXPECT_LT((T.translation() - p_des).norm(), 1e-12) << "yaw " << yaw;
    EXPECT_LT(Eigen::AngleAxisd(T.linear().transpose() * R_des).angle(), 1e-9);
  }
}

TEST(BaseTarget, PitchedEeTargetKeepsTheBaseLevelAndThePositionExact) {
  const Eigen::Isometry3d T0 = arm::forward_kinematics(kArm, kArm.q_nominal.data());
  const Eigen::Vector3d p_des(0.5, 0.5, 1.0);
  const Eigen::Matrix3d R_des = math::euler_zyx_to_rotation({0.0, 0.3, 0.4});
  const control::LevelPose b = control::base_target_for_ee(T0, p_des, R_des);
  EXPECT_NEAR(b.yaw, 0.4, 1e-12);
  const Eigen::Isometry3d T =
      arm::whole_body_fk(kArm, b.position, Eigen::Vector3d(0, 0, b.yaw), kArm.q_nominal.data());
  EXPECT_LT((T.translation() - p_des).norm(), 1e-12);
}

TEST(BasePd, ForceIsMassTimesPdOfTheErrors) {
  control::BasePdParams p;
  p.mass = 2.0;
  p.kp_position = 4.0;
  p.kd_position = 3.0;
  p.max_force = 100.0;
  const control::BasePd pd(p);
  msgs::BaseState s;
  s.p = {1.0, 2.0, 3.0};
  s.v = {0.1, 0.0, -0.2};
  const control::BaseWrench w = pd.compute(s, {1.1, 1.8, 3.05}, {0.0, 0.5, 0.0}, 0.0);
  // f = 2 (4 (0.1, -0.2, 0.05) + 3 (-0.1, 0.5, 0.2))
  EXPECT_LT((w.f - Eigen::Vector3d(0.2, 1.4, 1.6)).norm(), 1e-12);
  EXPECT_FALSE(w.force_saturated);
  EXPECT_LT(w.tau.norm(), 1e-12);  // level, at the target yaw, not rotating
}

TEST(BasePd, ForceAndTorqueSaturateKeepingTheirDirection) {
  control::BasePdParams p;
  p.max_force = 5.0;
  p.max_torque = 0.5;
  const control::BasePd pd(p);
  msgs::BaseState s;
  s.eta = {0.4, -0.3, 0.0};
  const Eigen::Vector3d e(3.0, -4.0, 0.0);
  const control::BaseWrench w = pd.compute(s, e, Eigen::Vector3d::Zero(), 0.0);
  EXPECT_TRUE(w.force_saturated);
  EXPECT_NEAR(w.f.norm(), 5.0, 1e-12);
  EXPECT_LT((w.f.normalized() - e.normalized()).norm(), 1e-12);
  EXPECT_TRUE(w.torque_saturated);
  EXPECT_NEAR(w.tau.norm(), 0.5, 1e-12);
}

TEST(BasePd, AttitudeTorqueMatchesHandComputedValues) {
  control::BasePdParams p;
  p.inertia = {0.1, 0.2, 0.4};
  p.kp_attitude = 50.0;
  p.kd_attitude = 10.0;
  p.max_torque = 100.0;
  const control::BasePd pd(p);
  msgs::BaseState s;
  // Pure roll of 0.1 rad, target level: e_R = (-0.1, 0, 0).
  s.eta = {0.1, 0.0, 0.0};
  s.omega = {0.0, 0.2, -0.1};
  control::BaseWrench w = pd.compute(s, s.p, s.v, 0.0);
  EXPECT_LT((w.attitude_error - Eigen::Vector3d(-0.1, 0, 0)).norm(), 1e-12);
  EXPECT_LT((w.tau - Eigen::Vector3d(0.1 * 50 * -0.1, 0.2 * -10 * 0.2, 0.4 * -10 * -0.1)).norm(),
            1e-12);
  // Yaw error across the +-pi cut: from 3.1 to -3.1 is +0.083 rad, not -6.2.
  s.eta = {0.0, 0.0, 3.1};
  s.omega.setZero();
  w = pd.compute(s, s.p, s.v, -3.1);
  const double e = 2 * M_PI - 6.2;
  EXPECT_LT((w.tau - Eigen::Vector3d(0, 0, 0.4 * 50 * e)).norm(), 1e-9);
}
