// The handheld UMI device: same layout and start as the aerial vehicle for a
// seed, follows the hand, and is stopped by the wall (real contact).
#include <gtest/gtest.h>

#include "amflow/arm/arm_description.hpp"
#include "amflow/sim/handheld.hpp"
#include "amflow/sim/simulator.hpp"

using namespace amflow;
using namespace amflow::sim;

namespace {
HandheldConfig config(std::uint64_t seed) {
  HandheldConfig c;
  c.seed = seed;
  c.enable_camera = false;
  return c;
}
// The EE pose aligned with the hole, tool tip `s` past its face, offset `dz` above its axis.
Eigen::Isometry3d aligned(const HandheldSimulator& sim, double s, double dz) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();  // EE x = world x = hole axis
  const double stick = TaskGeometry{}.stick_length;
  T.translation() = sim.layout().hole_center + Eigen::Vector3d(s - stick, 0.0, dz);
  return T;
}
void run(HandheldSimulator& sim, double seconds) {
  const int n = static_cast<int>(seconds / sim.timestep());
  for (int i = 0; i < n; ++i) sim.step();
}
}  // namespace

TEST(Handheld, SameHoleAndStartAsTheAerialVehicleForASeed) {
  SimConfig ac;
  ac.seed = 17;
  ac.sensors.enable_camera = ac.sensors.enable_lidar = false;
  Simulator aerial(ac);
  HandheldSimulator hand(config(17));
  EXPECT_LT((aerial.layout().hole_center - hand.layout().hole_center).norm(), 1e-12);
  // The device starts at the EE pose of the vehicle's initial base pose and
  // arm joints, where the aerial arm rests too (its servo references hold
  // the gravity sag): both cameras start with the same view.
  const Eigen::Isometry3d fk =
      arm::whole_body_fk(arm::default_arm(), aerial.layout().base_position,
                         aerial.layout().base_eta, aerial.layout().q_arm.data());
  EXPECT_LT((fk.translation() - hand.initial_ee().translation()).norm(), 1e-12);
  EXPECT_LT((aerial.ee_pose().translation() - hand.initial_ee().translation()).norm(), 1e-3);
  EXPECT_LT(Eigen::AngleAxisd(aerial.ee_pose().linear().transpose() * hand.initial_ee().linear())
                .angle(),
            1e-3);
  EXPECT_LT((hand.ee_pose().translation() - hand.initial_ee().translation()).norm(), 1e-9);
  HandheldSimulator other(config(18));
  EXPECT_GT((other.layout().hole_center - hand.layout().hole_center).norm(), 1e-3);
}

TEST(Handheld, FollowsTheHandAndHoldsStillWithoutGravitySag) {
  HandheldSimulator sim(config(3));
  run(sim, 0.5);  // held still: gravity is cancelled, nothing drifts
  EXPECT_LT((sim.ee_pose().translation() - sim.initial_ee().translation()).norm(), 1e-4);
  Eigen::Isometry3d target = sim.initial_ee();
  target.translation() += Eigen::Vector3d(0.05, -0.03, 0.02);
  target.rotate(Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitZ()));
  sim.set_target(target, 0.02);
  run(sim, 0.5);  // 25 time constants of the grip
  EXPECT_LT((sim.ee_pose().translation() - target.translation()).norm(), 1e-3);
  EXPECT_LT(Eigen::AngleAxisd(sim.ee_pose().linear().transpose() * target.linear()).angle(), 0.01);
  EXPECT_NEAR(sim.gripper_width(), 0.02, 1e-4);
}

TEST(Handheld, StickGoesThroughTheHoleButIsStoppedByTheWall) {
  for (double dz : {0.0, 0.08}) {
    HandheldSimulator sim(config(6));
    sim.set_target(aligned(sim, -0.05, dz), 0.02);
    run(sim, 0.6);
    sim.set_target(aligned(sim, 0.05, dz), 0.02);  // the hand pushes 5 cm past the face
    run(sim, 1.5);
    const double depth = sim.task().depth(sim.stick_tip());
    if (dz == 0.0) {
      EXPECT_TRUE(sim.task().success());
      EXPECT_GT(depth, 0.04);
    } else {
      EXPECT_FALSE(sim.task().success());
      EXPECT_LT(depth, 0.005) << "the stick went into the wall";
    }
  }
}
