// Allocation: rank, round trip, the matrix against the compiled MuJoCo rotor
// sites, the analytic hover thrust, the saturation policy and the motor lag.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <cmath>

#include "amflow/rng.hpp"
#include "amflow/sim/simulator.hpp"

using namespace amflow;
using namespace amflow::sim;

TEST(SimAllocation, MatrixHasFullRank) {
  Allocation a;
  Eigen::JacobiSVD<Matrix6d> svd(a.matrix());
  EXPECT_EQ(svd.rank(), 6);
  // Well conditioned enough to use: smallest singular value not negligible.
  EXPECT_GT(svd.singularValues()(5) / svd.singularValues()(0), 1e-2);
}

TEST(SimAllocation, UntiltedHexarotorIsRankDeficient) {
  // Sanity of the rank check itself: without tilt no lateral force exists.
  HexarotorParams p;
  p.tilt = 0.0;
  Allocation a(p);
  Eigen::JacobiSVD<Matrix6d> svd(a.matrix());
  EXPECT_EQ(svd.rank(), 4);
}

TEST(SimAllocation, WrenchThrustsWrenchRoundTrip) {
  Allocation a;
  Rng rng(7);
  for (int k = 0; k < 100; ++k) {
    Vector6d w;
    for (int i = 0; i < 6; ++i) w(i) = rng.uniform(-10, 10);
    const Vector6d back = a.wrench_of(a.thrusts_for(w));
    EXPECT_LT((back - w).norm(), 1e-9 * (1 + w.norm()));
  }
}

TEST(SimAllocation, MatrixMatchesTheCompiledRotorSites) {
  // Reference: sum r x (T n) + spin k_m T n over the site frames MuJoCo
  // compiled from the MJCF (positions and z axes relative to the base).
  SimConfig c;
  c.sensors.enable_camera = c.sensors.enable_lidar = false;
  Simulator sim(c);
  const mjModel* m = sim.model();
  const int base = mj_name2id(m, mjOBJ_BODY, "base");
  const double km = c.scene.hexarotor.drag_to_thrust;
  for (int i = 0; i < 6; ++i) {
    const int s = mj_name2id(m, mjOBJ_SITE, ("rotor" + std::to_string(i)).c_str());
    ASSERT_GE(s, 0);
    ASSERT_EQ(m->site_bodyid[s], base);
    const Eigen::Vector3d r(m->site_pos[3 * s], m->site_pos[3 * s + 1], m->site_pos[3 * s + 2]);
    const Eigen::Quaterniond q(m->site_quat[4 * s], m->site_quat[4 * s + 1],
                               m->site_quat[4 * s + 2], m->site_quat[4 * s + 3]);
    const Eigen::Vector3d n = q * Eigen::Vector3d::UnitZ();
    const double spin = (i % 2 == 0) ? 1.0 : -1.0;
    Vector6d col;
    col << n, r.cross(n) + spin * km * n;
    EXPECT_LT((col - sim.allocation().matrix().col(i)).norm(), 1e-6) << "rotor " << i;
    // Tilt about the radial arm by +/- 25 deg.
    EXPECT_NEAR(std::acos(n.z()), c.scene.hexarotor.tilt, 1e-6);
    EXPECT_NEAR(n.dot(Eigen::Vector3d(r.x(), r.y(), 0).normalized()), 0.0, 1e-6);
  }
}

TEST(SimAllocation, LevelHoverNeedsEqualThrustsOfMgOverSixCosTilt) {
  HexarotorParams p;
  Allocation a(p);
  const double m = 3.9, g = 9.81;
  const auto r = a.allocate(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(),
                            Eigen::Matrix3d::Identity(), m, Eigen::Vector3d::Zero(), g);
  EXPECT_FALSE(r.saturated);
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(r.thrusts(i), m * g / (6 * std::cos(p.tilt)), 1e-9);
}

TEST(SimAllocation, GravityMomentOfAnOffsetComIsCompensated) {
  Allocation a;
  const double m = 3.9, g = 9.81;
  const Eigen::Vector3d com(0.05, -0.01, -0.03);
  const auto r = a.allocate(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(),
                            Eigen::Matrix3d::Identity(), m, com, g);
  const Vector6d w = a.wrench_of(r.thrusts);
  // Net moment about the centre of mass is zero, force is m g up.
  EXPECT_LT((w.head<3>() - Eigen::Vector3d(0, 0, m * g)).norm(), 1e-9);
  EXPECT_LT((w.tail<3>() - com.cross(w.head<3>())).norm(), 1e-9);
}

TEST(SimAllocation, SaturationKeepsLimitsHoverAndCommandDirection) {
  HexarotorParams p;
  Allocation a(p);
  const double m = 3.9, g = 9.81;
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const Eigen::Vector3d f(200, -50, 30), tau(3, -2, 1);
  const auto r = a.allocate(f, tau, R, m, Eigen::Vector3d::Zero(), g);
  EXPECT_TRUE(r.saturated);
  EXPECT_GT(r.scale, 0.0);
  EXPECT_LT(r.scale, 1.0);
  for (int i = 0; i < 6; ++i) {
    EXPECT_GE(r.thrusts(i), p.thrust_min - 1e-9);
    EXPECT_LE(r.thrusts(i), p.thrust_max + 1e-9);
  }
  // Produced wrench = gravity compensation + scale * command.
  const Vector6d w = a.wrench_of(r.thrusts);
  Vector6d expect;
  expect << R.transpose() * (Eigen::Vector3d(0, 0, m * g) + r.scale * f), r.scale * tau;
  EXPECT_LT((w - expect).norm(), 1e-6);
}

TEST(SimAllocation, MotorLagReachesSixtyThreePercentAfterOneTimeConstant) {
  MotorBank mb(0.03);
  mb.reset(Vector6d::Zero());
  const Vector6d cmd = Vector6d::Constant(10.0);
  for (int k = 0; k < 30; ++k) mb.step(cmd, 0.001);
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(mb.thrusts()(i), 10.0 * (1 - std::exp(-1.0)), 1e-9);
}
