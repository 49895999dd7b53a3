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
  task::TaskMetrics tm(arm::default_arm().reach());
  const double L = 0.59;  // 0.05 + 0.22 + 0.20 + 0.12 (shared arm test)
  tm.add({0, 0, 0}, {0.03, 0.04, 0}, {0.01, 0.0, 1.0});  // error 5 cm
  tm.add({1, 1, 1}, {1, 1, 1}, {0.03, 0.04, -2.0});      // error 0, tilt 0.05 rad
  tm.add({0, 0, 0}, {0, 0, -0.1}, {0.0, -0.02, 0.0});    // error 10 cm
  EXPECT_NEAR(tm.rho_ee(), (0.05 + 0.0 + 0.1) / 3 / L, 1e-12);
  EXPECT_NEAR(tm.u_tilt_deg(), 0.05 * 180 / M_PI, 1e-12);
  EXPECT_EQ(tm.samples(), 3u);
}

namespace {
// PD stand-in for the MPC: flies the settled level-arm tip along
// hole + lateral + depth(t) * axis; calls `each` after every step.
template <class F>
void pd_insertion(Simulator& sim, const Eigen::Vector3d& lateral, int steps, F each) {
  const Eigen::Vector3d hole = sim.layout().hole_center;
  sim.set_kinematic_state(sim.layout().base_position, Eigen::Quaterniond::Identity(), kLevelArm,
                          true);
  const Eigen::Vector3d off = sim.stick_tip() - sim.layout().base_position;
  const double m = sim.total_mass();
  msgs::WholeBodyCommand cmd;
  cmd.q_ref = kLevelArm;
  cmd.gripper_width = 0.02;
  for (int k = 0; k < steps; ++k) {
    const double t = k * sim.timestep();
    // Approach for 2.5 s, then advance 9 cm along the hole axis in 2.25 s.
    const double depth = t < 2.5 ? -0.05 : std::min(-0.05 + 0.04 * (t - 2.5), 0.04);
    const Eigen::Vector3d tip_des = hole + lateral + depth * sim.layout().hole_axis;
    const auto s = sim.base_state();
    cmd.f = m * (9.0 * (tip_des - off - s.p) - 5.4 * s.v);
    cmd.tau = -Eigen::Vector3d(11.0, 11.0, 14.0).cwiseProduct(s.eta) -
              Eigen::Vector3d(1.4, 1.4, 1.8).cwiseProduct(s.omega);
    sim.set_command(cmd);
    sim.step();
    each(tip_des, s);
  }
}
}  // namespace

TEST(SimTask, OffsetStickTouchesTheRimAndStaysStable) {
  // 18 mm off the axis the 10 mm stick overlaps the 25 mm rim by 3 mm: it
  // must really touch a rim box (it may then slide in or jam).
  Simulator sim(config(2));
  const mjModel* m = sim.model();
  const int stick = mj_name2id(m, mjOBJ_GEOM, "stick");
  const int hole_body = mj_name2id(m, mjOBJ_BODY, "task_hole");
  bool rim_contact = false;
  double max_tilt = 0;
  pd_insertion(sim, Eigen::Vector3d(0, 0.018, 0), 5000,
               [&](const Eigen::Vector3d&, const msgs::BaseState& s) {
                 const mjData* d = sim.data();
                 for (int c = 0; c < d->ncon; ++c) {
                   const int g1 = d->contact[c].geom1, g2 = d->contact[c].geom2;
                   const int other = g1 == stick ? g2 : (g2 == stick ? g1 : -1);
                   if (other >= 0 && m->geom_bodyid[other] == hole_body) rim_contact = true;
                 }
                 max_tilt = std::max(max_tilt, std::hypot(s.eta.x(), s.eta.y()));
               });
  EXPECT_TRUE(rim_contact);
  EXPECT_TRUE(sim.base_state().p.allFinite());
  EXPECT_LT(max_tilt, 10 * M_PI / 180);
}

TEST(SimTask, SimplePdControllerInsertsTheStickFromRandomHoles) {
  // End to end with physics: a PD law on the true state (a stand-in for the
  // MPC) flies the tip to 5 cm in front of the hole, then pushes it 4 cm
  // deep. The fully actuated base keeps level; the arm holds a level pose.
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    Simulator sim(config(seed));
    task::TaskMetrics metrics(arm::default_arm().reach());
    pd_insertion(sim, Eigen::Vector3d::Zero(), 5000,
                 [&](const Eigen::Vector3d& tip_des, const msgs::BaseState& s) {
                   metrics.add(sim.stick_tip(), tip_des, s.eta);
                 });
    EXPECT_TRUE(sim.task().success())
        << "seed " << seed << " final depth " << sim.task().depth(sim.stick_tip()) << " radial "
        << sim.task().radial(sim.stick_tip());
    EXPECT_LT(metrics.u_tilt_deg(), 4.0) << "seed " << seed;  // the paper's bound
  }
}
