// Same seed: identical sensor streams; different seed: different streams.
#include <gtest/gtest.h>

#include <vector>

#include "amflow/sim/simulator.hpp"

using namespace amflow;
using namespace amflow::sim;

namespace {
struct Streams {
  std::vector<double> imu, mocap, joints, lidar;
  std::vector<double> gt;
};
Streams record(std::uint64_t seed) {
  SimConfig c;
  c.seed = seed;
  c.scene.world = "outdoor_field";  // wind on: its gusts are seeded too
  c.sensors.enable_camera = false;
  Simulator sim(c);
  msgs::WholeBodyCommand cmd;
  cmd.f = Eigen::Vector3d(0.5, 0.2, 0.0);
  cmd.q_ref = sim.arm_reference();
  cmd.gripper_width = 0.02;
  sim.set_command(cmd);
  Streams s;
  for (int i = 0; i < 250; ++i) {
    const auto& o = sim.step();
    if (o.imu_new)
      for (int k = 0; k < 3; ++k) {
        s.imu.push_back(o.imu.angular_velocity(k));
        s.imu.push_back(o.imu.linear_acceleration(k));
      }
    if (o.mocap_new)
      for (int k = 0; k < 3; ++k) s.mocap.push_back(o.mocap.position(k));
    if (o.joints_new)
      s.joints.insert(s.joints.end(), o.joints.velocity.begin(), o.joints.velocity.end());
    if (o.ground_truth_new)
      for (int k = 0; k < 3; ++k) s.gt.push_back(o.ground_truth.p(k));
    if (o.lidar_new)
      for (const auto& p : sim.lidar_scan().points) s.lidar.push_back(p.x + p.y + p.z);
  }
  return s;
}
}  // namespace

TEST(SimDeterminism, SameSeedGivesIdenticalStreams) {
  const Streams a = record(17), b = record(17);
  ASSERT_FALSE(a.imu.empty());
  ASSERT_FALSE(a.mocap.empty());
  ASSERT_FALSE(a.lidar.empty());
  EXPECT_EQ(a.imu, b.imu);
  EXPECT_EQ(a.mocap, b.mocap);
  EXPECT_EQ(a.joints, b.joints);
  EXPECT_EQ(a.lidar, b.lidar);
  EXPECT_EQ(a.gt, b.gt);
}

TEST(SimDeterminism, DifferentSeedGivesDifferentStreams) {
  const Streams a = record(17), b = record(18);
  EXPECT_NE(a.imu, b.imu);
  EXPECT_NE(a.mocap, b.mocap);
  EXPECT_NE(a.joints, b.joints);
  EXPECT_NE(a.lidar, b.lidar);
}
