// DLS IK against the plain forward kinematics (arm::whole_body_fk composes
// the transforms; it does not use the Jacobians the solver iterates with).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "amflow/arm/arm_description.hpp"
#include "amflow/math/rotation.hpp"
#include "dls_ik.hpp"

using namespace amflow;

namespace {
const arm::ArmDescription& kArm = arm::default_arm();

double angle_between(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle();
}
}  // namespace

TEST(DlsIk, ConvergesToReachableTargetsCheckedWithForwardKinematics) {
  ik::DlsIkOptions o;
  o.iterations = 60;
  o.posture_weight = 0.0;  // a reachable pose: the exact solution is the minimum
  o.damping = 0.02;
  const ik::DlsIk solver(kArm, kArm.q_nominal, o);
  std::mt19937 gen(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<double> q_true(4);
    for (int i = 0; i < 4; ++i) q_true[i] = kArm.q_nominal[i] + 0.5 * u(gen);
    const Eigen::Vector3d p(u(gen), u(gen), 1.5 + 0.2 * u(gen));
    const Eigen::Vector3d eta(0.1 * u(gen), 0.1 * u(gen), M_PI * u(gen));
    const Eigen::Isometry3d T = arm::whole_body_fk(kArm, p, eta, q_true.data());
    std::vector<double> q = kArm.q_nominal;
    const ik::DlsIkResult r = solver.solve(p, eta, T.translation(), T.linear(), q.data());
    const Eigen::Isometry3d T_sol = arm::whole_body_fk(kArm, p, eta, q.data());
    EXPECT_TRUE(r.finite);
    EXPECT_LT((T_sol.translation() - T.translation()).norm(), 1e-5) << "trial " << trial;
    EXPECT_LT(angle_between(T_sol.linear(), T.linear()), 1e-4) << "trial " << trial;
    // The reported residual is the one FK gives.
    EXPECT_NEAR(r.position_error, (T_sol.translation() - T.translation()).norm(), 1e-9);
  }
}

TEST(DlsIk, PositionOnlyTargetIsReachedWithLowOrientationWeight) {
  // The target 6 cm closer, 5 cm left and 4 cm up (q0 is nearly stretched:
  // forward is out of reach); the level orientation target competes weakly.
  ik::DlsIkOptions o;
  o.iterations = 40;
  o.orientation_weight = 0.05;
  const ik::DlsIk solver(kArm, kArm.q_nominal, o);
  const Eigen::Vector3d p(0, 0, 1.5), eta = Eigen::Vector3d::Zero();
  const Eigen::Isometry3d T0 = arm::whole_body_fk(kArm, p, eta, kArm.q_nominal.data());
  const Eigen::Vector3d target = T0.translation() + Eigen::Vector3d(-0.06, 0.05, 0.04);
  std::vector<double> q = kArm.q_nominal;
  const ik::DlsIkResult r = solver.solve(p, eta, target, T0.linear(), q.data());
  const Eigen::Vector3d reached = arm::whole_body_fk(kArm, p, eta, q.data()).translation();
  EXPECT_LT((reached - target).norm(), 1.5e-3);  // the posture term biases it slightly
  EXPECT_LT(r.position_error, 1.5e-3);
}

TEST(DlsIk, UnreachableTargetsKeepJointsInsideTheirLimits) {
  ik::DlsIkOptions o;
  o.iterations = 30;
  const ik::DlsIk solver(kArm, kArm.q_nominal, o);
  const Eigen::Vector3d p(0, 0, 1.5), eta = Eigen::Vector3d::Zero();
  // Behind the vehicle (needs > 90 deg of shoulder yaw), far above, far below.
  for (const Eigen::Vector3d& target :
       {Eigen::Vector3d(-1.0, 0.1, 1.5), Eigen::Vector3d(0.3, 0.0, 3.0),
        Eigen::Vector3d(0.3, 0.0, 0.0)}) {
    std::vector<double> q = kArm.q_nominal;
    const ik::DlsIkResult r = solver.solve(p, eta, target, Eigen::Matrix3d::Identity(), q.data());
    EXPECT_TRUE(r.finite);
    for (int i = 0; i < 4; ++i) {
      EXPECT_GE(q[i], kArm.joints[i].lower) << "joint " << i;
      EXPECT_LE(q[i], kArm.joints[i].upper) << "joint " << i;
    }
    EXPECT_GT(r.position_error, 0.1);  // it is honest about not getting there
  }
}

TEST(DlsIk, NonFiniteTargetReportsFailureAndLeavesTheJointsFinite) {
  const ik::DlsIk solver(kArm, kArm.q_nominal);
  std::vector<double> q = kArm.q_nominal;
  const Eigen::Vector3d nan_target(std::nan(""), 0, 1);
  const ik::DlsIkResult r = solver.solve(Eigen::Vector3d(0, 0, 1.5), Eigen::Vector3d::Zero(),
                                         nan_target, Eigen::Matrix3d::Identity(), q.data());
  EXPECT_FALSE(r.finite);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(q[i], kArm.q_nominal[i]);
}

TEST(DlsIk, RejectsPostureOfTheWrongSizeWithSizesInTheMessage) {
  try {
    ik::DlsIk solver(kArm, {0.0, 0.1});
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "DlsIk: q0 has 2 values, the arm has 4 joints");
  }
}
