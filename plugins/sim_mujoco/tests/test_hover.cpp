// Closed physics: gravity compensation holds a hover, a commanded force gives
// the acceleration Newton predicts, and arm motion disturbs the base.
#include <gtest/gtest.h>

#include "amflow/sim/simulator.hpp"

using namespace amflow;
using namespace amflow::sim;

namespace {
SimConfig physics_only(std::uint64_t seed) {
  SimConfig c;
  c.seed = seed;
  c.sensors.enable_camera = c.sensors.enable_lidar = false;
  return c;
}
double tilt(const msgs::BaseState& s) { return std::hypot(s.eta.x(), s.eta.y()); }
}  // namespace

TEST(SimHover, GravityCompensationAloneStaysPut) {
  for (std::uint64_t seed : {0u, 3u}) {
    Simulator sim(physics_only(seed));
    const auto s0 = sim.base_state();
    sim.run_for(2.0);
    const auto s1 = sim.base_state();
    EXPECT_LT((s1.p - s0.p).norm(), 0.01) << "seed " << seed;
    EXPECT_LT(tilt(s1), 0.2 * M_PI / 180) << "seed " << seed;
    EXPECT_LT(s1.v.norm(), 0.01) << "seed " << seed;
  }
}

TEST(SimHover, CommandedForceGivesNewtonsAcceleration) {
  Simulator sim(physics_only(1));
  const double m = sim.total_mass();
  const double a = 0.5;  // m/s^2 along world x
  msgs::WholeBodyCommand cmd;
  cmd.f = Eigen::Vector3d(m * a, 0, 0);
  cmd.q_ref = sim.layout().q_arm;
  cmd.gripper_width = 0.02;
  sim.set_command(cmd);
  const double T = 0.5, tau = sim.allocation().params().motor_time_constant;
  sim.run_for(T);
  // First-order lag: v(T) = a (T - tau (1 - e^{-T/tau})). Drag is tiny at 0.25 m/s.
  const double v_ref = a * (T - tau * (1 - std::exp(-T / tau)));
  const auto s = sim.base_state();
  EXPECT_NEAR(s.v.x(), v_ref, 0.03 * v_ref);
  EXPECT_NEAR(s.v.z(), 0.0, 0.01);
  EXPECT_LT(tilt(s), 0.5 * M_PI / 180);
}

TEST(SimHover, ArmMotionDisturbsTheBase) {
  Simulator still(physics_only(2)), moving(physics_only(2));
  msgs::WholeBodyCommand cmd;
  cmd.q_ref = moving.layout().q_arm;
  cmd.q_ref[0] += 0.8;  // swing the yaw joint
  cmd.q_ref[1] -= 0.5;
  cmd.gripper_width = 0.02;
  moving.set_command(cmd);
  still.run_for(0.5);
  moving.run_for(0.5);
  const auto a = still.base_state(), b = moving.base_state();
  // Reaction torque on the base: its yaw and attitude change measurably.
  EXPECT_GT(std::abs(b.eta.z() - a.eta.z()) + tilt(b), 2e-3);
  EXPECT_LT(std::abs(a.eta.z() - still.layout().base_eta.z()), 1e-3);
}
