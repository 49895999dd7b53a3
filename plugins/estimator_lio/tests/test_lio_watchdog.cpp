// The LIO node's watchdogs in closed loop: the LiDAR or the IMU stops (test
// gates from plugins/common_control) and the published state is flagged
// kUnreliable, for the time the metrics say.
#include <gtest/gtest.h>

#include <cstdint>

#include "amflow/msgs/base_state.hpp"
#include "test_support.hpp"

using namespace amflow;

namespace {
// Hover on ground truth in the outdoor field; the LIO reads the IMU and the
// LiDAR through gates that stop at `imu_stop` / `lidar_stop`.
std::string pipeline(double duration, double imu_stop, double lidar_stop, const std::string& lio) {
  return R"(amflow: 2
plugins: [sim_mujoco, estimator_lio, controller_ik, test_gates]
clock: { duration: )" +
         std::to_string(duration) + R"(, seed: 1 }
nodes:
  sim:
    type: mujoco_sim
    inputs: { command: hold.command }
    params: { world: outdoor_field, randomize: false, enable_camera: false, stand_time: 1.0 }
  igate: { type: imu_gate, trigger: in, inputs: { in: sim.imu }, params: { stop_at: )" +
         std::to_string(imu_stop) + R"( } }
  lgate: { type: cloud_gate, trigger: in, inputs: { in: sim.lidar }, params: { stop_at: )" +
         std::to_string(lidar_stop) + R"( } }
  lio:
    type: lio_estimator
    )" + lio +
         R"(
    inputs: { imu: igate.out, lidar: lgate.out }
  hold: { type: base_hold, inputs: { state: sim.ground_truth }, rate: 200 }
record: [lio.state]
)";
}

bool unreliable(const Series& s, std::size_t i) {
  return (static_cast<std::uint32_t>(test::at(s, i, "flags")) & msgs::BaseState::kUnreliable) != 0;
}
}  // namespace

TEST(LioWatchdog, FlagsTheStateUnreliableWhenScansStopArriving) {
  // Scans stop at 3 s: flagged from 3.5 s (lidar_timeout 0.5 s) to the end.
  auto l = test::load_text(pipeline(5.0, 1000, 3.0, "trigger: imu"));
  const RunResult r = l->run();
  ASSERT_EQ(r.status, RunStatus::kCompleted) << r.message;
  EXPECT_NEAR(r.metrics.at("lio.lidar_timeout_seconds"), 1.5, 0.11);
  EXPECT_EQ(r.metrics.at("lio.imu_timeout_seconds"), 0.0);
  const Series& s = test::series(l->recorder, "lio.state");
  std::size_t good_before = 0, flagged_after = 0, after = 0;
  for (std::size_t i = 0; i < s.rows(); ++i) {
    if (s.t[i] > 2.0 && s.t[i] < 3.0 && !unreliable(s, i)) ++good_before;
    if (s.t[i] > 3.65) {
      ++after;
      if (unreliable(s, i)) ++flagged_after;
    }
  }
  EXPECT_GT(good_before, 150u);  // 200 Hz, reliable before the fault
  EXPECT_GT(after, 200u);
  EXPECT_EQ(flagged_after, after);
}

TEST(LioWatchdog, RepublishesTheLastStateFlaggedWhenTheImuStops) {
  // Stepped at 200 Hz (not on the IMU): the IMU stops at 3 s; from 3.05 s
  // the last state is published again, flagged, with its old stamp.
  auto l = test::load_text(pipeline(4.0, 3.0, 1000, "rate: 200"));
  const RunResult r = l->run();
  ASSERT_EQ(r.status, RunStatus::kCompleted) << r.message;
  EXPECT_NEAR(r.metrics.at("lio.imu_timeout_seconds"), 0.95, 0.02);
  const Series& s = test::series(l->recorder, "lio.state");
  ASSERT_GT(s.rows(), 0u);
  double last_stamp = 0.0;
  std::size_t flagged = 0;
  for (std::size_t i = 0; i < s.rows(); ++i) {
    last_stamp = std::max(last_stamp, s.t[i]);
    if (unreliable(s, i) && s.t[i] > 2.9) ++flagged;
  }
  EXPECT_LE(last_stamp, 3.0 + 1e-9);  // no state newer than the last IMU sample
  EXPECT_GT(flagged, 150u);           // ~190 republished, flagged
}
