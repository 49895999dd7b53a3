// Task metrics: the success detector on scripted motions (kinematic and with
// real contact), and rho_ee / U_tilt against hand-computed values.
#include <gtest/gtest.h>

#include <cmath>

#include "amflow/arm/arm_description.hpp"
#include "amflow/sim/simulator.hpp"

using namespace amflow;
using namespace amflow::sim;

namespace {
// Level arm (pitch joints summing to zero): the stick points along world x.
const std::vector<double> kLevelArm{0.0, 0.3, -0.6, 0.3};

SimConfig config(std::uint64_t seed) {
  SimConfig c;
  c.seed = seed;
  c.sensors.enable_camera = c.sensors.enable_lidar = false;
  return c;
}
// Base position that puts the stick tip at `tip` (base level, yaw 0).
Eigen::Vector3d base_for_tip(Simulator& sim, const Eigen::Vector3d& tip, bool settle = false) {
  const Eigen::Vector3d p0(0, 0, 1.5);
  sim.set_kinematic_state(p0, Eigen::Quaterniond::Identity(), kLevelArm, settle);
  return tip - (sim.stick_tip() - p0);
}
}  // namespace

TEST(SimTask, StickDrivenThroughTheHoleSucceeds) {
  Simulator sim(config(5));
  const Eigen::Vector3d hole = sim.layout().hole_center;
  bool ever = false;
  for (double s = -0.10; s <= 0.05; s += 0.005) {
    const Eigen::Vector3d tip = hole + Eigen::Vector3d(s, 0.004, -0.003);
    sim.set_kinematic_state(base_for_tip(sim, tip), Eigen::Quaterniond::Identity(), kLevelArm);
    ASSERT_LT((sim.stick_tip() - tip).norm(), 1e-9);
    EXPECT_EQ(sim.task().inserted(tip), s >= 0.02 - 1e-12) << s;
    ever = ever || sim.task().inserted(tip);
  }
  EXPECT_TRUE(ever);
  EXPECT_TRUE(sim.task().success());
}

TEST(SimTask, StickDrivenIntoTheWallFails) {
  Simulator sim(config(5));
  const Eigen::Vector3d hole = sim.layout().hole_center;
  for (double s = -0.10; s <= 0.05; s += 0.005) {
    const Eigen::Vector3d tip = hole + Eigen::Vector3d(s, 0.0, 0.12);  // 12 cm above the hole
    sim.set_kinematic_state(base_for_tip(sim, tip), Eigen::Quaterniond::Identity(), kLevelArm);
  }
  EXPECT_FALSE(sim.task().success());
}

TEST(SimTask, PushedStickGoesThroughTheHoleButIsStoppedByTheWall) {
  // Real contact: the same push succeeds when aligned with the hole and is
  // stopped by the wall 8 cm off it.
  for (double dy : {0.0, 0.08}) {
    Simulator sim(config(6));
    const Eigen::Vector3d tip0 = sim.layout().hole_center + Eigen::Vector3d(-0.03, dy, 0.0);
    // The servos sag under gravity: place the settled arm's tip.
    sim.set_kinematic_state(base_for_tip(sim, tip0, true), Eigen::Quaterniond::Identity(),
                            kLevelArm, true);
    ASSERT_LT((sim.stick_tip() - tip0).norm(), 1e-6);
    msgs::WholeBodyCommand cmd;
    cmd.f = Eigen::Vector3d(0.4 * sim.total_mass(), 0, 0);  // 0.4 m/s^2 forward
    cmd.q_ref = kLevelArm;
    cmd.gripper_width = 0.02;
    sim.set_command(cmd);
    double max_depth = -1;
    for (int i = 0; i < 800; ++i) {
      sim.step();
      max_depth = std::max(max_depth, sim.task().depth(sim.stick_tip()));
    }
    if (dy == 0.0) {
      EXPECT_TRUE(sim.task().success());
      EXPECT_GT(max_depth, 0.02);
    } else {
      EXPECT_FALSE(sim.task().success());
      EXPECT_LT(max_depth, 0.005);  // the wall holds (contact softness only)
    }
  }
}

TEST(SimTask, RhoEeAndTiltMatchHandComputedValues) {
  TaskMetrics tm(arm::default_arm().reach());
  const double L = 0.59;  // 0.05 + 0.22 + 0.20 + 0.12 (shared arm test)
  tm.add({0, 0, 0}, {0.03, 0.04, 0}, {0.01, 0.0, 1.0});  // error 5 cm
  tm.add({1, 1, 1}, {1, 1, 1}, {0.03, 0.04, -2.0});      // error 0, tilt 0.05 rad
  tm.add({0, 0, 0}, {0, 0, -0.1}, {0.0, -0.02, 0.0});    // error 10 cm
  EXPECT_NEAR(tm.rho_ee(), (0.05 + 0.0 + 0.1) / 3 / L, 1e-12);
  EXPECT_NEAR(tm.u_tilt_deg(), 0.05 * 180 / M_PI, 1e-12);
  EXPECT_EQ(tm.samples(), 3u);
}
