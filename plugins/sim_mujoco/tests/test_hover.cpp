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
  cmd.q_ref = sim.arm_reference();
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
  cmd.q_ref = moving.arm_reference();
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

TEST(SimHover, ImuReadsTheSpecificForceInTheBodyFrame) {
  // Noise-free IMU on a vehicle hovering with 10 deg of roll: it feels
  // R^T (0, 0, g) = (0, g sin(roll), g cos(roll)) and no rotation.
  SimConfig c = physics_only(3);
  c.sensors.imu.gyro_noise_density = c.sensors.imu.accel_noise_density = 0;
  c.sensors.imu.gyro_bias_random_walk = c.sensors.imu.accel_bias_random_walk = 0;
  c.sensors.imu.gyro_turn_on_bias = c.sensors.imu.accel_turn_on_bias = 0;
  Simulator sim(c);
  const double roll = 10.0 * M_PI / 180;
  sim.set_kinematic_state(sim.layout().base_position,
                          Eigen::Quaterniond(Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX())),
                          sim.layout().q_arm, true);
  sim.run_for(0.3);  // motors settle to the tilted hover thrusts
  Eigen::Vector3d acc = Eigen::Vector3d::Zero(), gyr = Eigen::Vector3d::Zero();
  int n = 0;
  for (int i = 0; i < 200; ++i) {
    const auto& o = sim.step();
    if (!o.imu_new) continue;
    acc += o.imu.linear_acceleration;
    gyr += o.imu.angular_velocity;
    ++n;
  }
  ASSERT_EQ(n, 40);
  acc /= n;
  gyr /= n;
  const double g = 9.81;
  EXPECT_NEAR(acc.x(), 0.0, 0.02);
  EXPECT_NEAR(acc.y(), g * std::sin(roll), 0.02);
  EXPECT_NEAR(acc.z(), g * std::cos(roll), 0.02);
  EXPECT_LT(gyr.norm(), 1e-3);
}

TEST(SimHover, OutdoorWindPushesTheVehicleDownwind) {
  SimConfig c = physics_only(4);
  c.scene.world = "outdoor_field";
  Simulator sim(c);
  const auto s0 = sim.base_state();
  sim.run_for(1.0);
  const auto s1 = sim.base_state();
  // Drag of the 3 m/s steady wind alone: F = 0.5 rho Cd A v^2, a = F / m.
  const WindParams& w = sim.wind().params();
  const double a = 0.5 * w.air_density * w.drag_coefficient * w.area * 9.0 / sim.total_mass();
  // Gusts (sigma_u ~0.8 m/s) change the drag by tens of percent: a broad band.
  EXPECT_GT(s1.v.x(), 0.4 * a * 1.0);
  EXPECT_LT(s1.v.x(), 2.0 * a * 1.0);
  EXPECT_GT(s1.p.x() - s0.p.x(), 0.0);
}

TEST(SimHover, SaturatedCommandStaysFiniteAndKeepsThrustLimits) {
  Simulator sim(physics_only(5));
  msgs::WholeBodyCommand cmd;
  cmd.f = Eigen::Vector3d(500, -300, 200);  // far beyond the rotors
  cmd.tau = Eigen::Vector3d(20, -20, 10);
  cmd.q_ref = {0.1, 0.2};  // wrong size: ignored, the arm keeps its references
  cmd.gripper_width = 0.02;
  sim.set_command(cmd);
  const std::vector<double> q0 = sim.layout().q_arm;
  sim.run_for(0.05);
  const auto& r = sim.last_allocation();
  EXPECT_TRUE(r.saturated);
  const auto& hp = sim.allocation().params();
  for (int i = 0; i < 6; ++i) {
    EXPECT_GE(sim.motors().thrusts()(i), hp.thrust_min - 1e-9);
    EXPECT_LE(sim.motors().thrusts()(i), hp.thrust_max + 1e-9);
  }
  const auto s = sim.base_state();
  EXPECT_TRUE(s.p.allFinite());
  EXPECT_TRUE(s.v.allFinite());
  // The servos kept the old references: the joints stay near them.
  const mjModel* m = sim.model();
  const int j0 = mj_name2id(m, mjOBJ_JOINT, "shoulder_yaw");
  EXPECT_NEAR(sim.data()->qpos[m->jnt_qposadr[j0]], q0[0], 0.05);
}

TEST(SimHover, TheLaunchStandHoldsTheVehicleAtRestUntilTheFirstCommand) {
  SimConfig c = physics_only(4);
  c.scene.world = "outdoor_field";  // wind on: the stand must take it
  c.stand_time = 0.3;
  Simulator sim(c);
  const auto s0 = sim.base_state();
  EXPECT_TRUE(sim.on_stand());
  Eigen::Vector3d f_mean = Eigen::Vector3d::Zero();
  int n = 0;
  for (int i = 0; i < 600; ++i) {  // 0.6 s, past stand_time, no command yet
    const auto& o = sim.step();
    if (o.imu_new) {
      f_mean += o.imu.linear_acceleration;
      ++n;
    }
  }
  const auto s1 = sim.base_state();
  EXPECT_TRUE(sim.on_stand());  // still waiting for a command
  EXPECT_LT(sim.released_at(), 0.0);
  EXPECT_LT((s1.p - s0.p).norm(), 2e-3);
  EXPECT_LT(s1.v.norm(), 5e-3);
  // At rest the IMU's mean specific force is gravity in the body frame
  // (up to its bias, a few mg): the alignment a LIO needs.
  ASSERT_GT(n, 50);
  f_mean /= n;
  EXPECT_NEAR(f_mean.norm(), 9.81, 0.1);
  // A command releases it: the wind then moves the hovering vehicle.
  msgs::WholeBodyCommand cmd;
  cmd.q_ref = sim.arm_reference();
  cmd.gripper_width = 0.02;
  sim.set_command(cmd);
  sim.step();
  EXPECT_FALSE(sim.on_stand());
  EXPECT_NEAR(sim.released_at(), 0.6, 2e-3);
  sim.run_for(2.0);
  EXPECT_GT((sim.base_state().p - s1.p).norm(), 0.02);
}

TEST(SimHover, JointsReportTheServoGoalsThatHoldTheSagAtRest) {
  // At rest the servos hold goals past the joints by their gravity sag; the
  // joints message carries both, so position - reference is the sag (the
  // shoulder and elbow pitch carry the arm: tens of mrad, the yaw none).
  Simulator sim(physics_only(3));
  const msgs::JointState* joints = nullptr;
  for (int i = 0; i < 20 && !joints; ++i) {
    const auto& o = sim.step();
    if (o.joints_new) joints = &o.joints;
  }
  ASSERT_NE(joints, nullptr);
  ASSERT_EQ(joints->reference.size(), joints->position.size());
  const double res = 2.0 * M_PI / 4096.0;  // both are in encoder counts
  EXPECT_NEAR(joints->position[0] - joints->reference[0], 0.0, 2.0 * res);
  EXPECT_GT(std::abs(joints->position[1] - joints->reference[1]), 0.02);
  // The reference is the goal that was commanded, clamped to the joint range.
  msgs::WholeBodyCommand cmd;
  cmd.q_ref = {0.1, 0.2, 9.0, -0.1};  // elbow far past its 135 deg limit
  cmd.gripper_width = 0.02;
  sim.set_command(cmd);
  for (int i = 0; i < 20; ++i) {
    const auto& o = sim.step();
    if (!o.joints_new) continue;
    EXPECT_NEAR(o.joints.reference[0], 0.1, res);
    EXPECT_NEAR(o.joints.reference[2], 135.0 * M_PI / 180.0, res);
  }
}
