// The LIO node through the real loader and engine against the simulator's
// ground truth: a hover (1 s relative error), a short flight around the
// structures (drift, ATE), and a run out to the open field corner (flagged
// degenerate, error bounded, no NaN), and a hover with an ideal IMU that
// isolates the scan matching's own error. The full 2-minute flight is
// pipelines/lio_outdoor_flight.yaml (numbers in docs/estimation.md).
#include <gtest/gtest.h>

#include "test_support.hpp"

using namespace amflow;

namespace {
// `sim_params`, `lio_params`: extra "key: value" entries of those nodes.
std::string pipeline(double duration, const std::string& waypoints,
                     const std::string& sim_params = "", const std::string& lio_params = "") {
  return R"(amflow: 2
plugins: [sim_mujoco, estimator_lio, controller_ik, eval_odometry]
clock: { duration: )" +
         std::to_string(duration) + R"(, seed: 1 }
nodes:
  sim:
    type: mujoco_sim
    inputs: { command: hold.command }
    params: { world: outdoor_field, randomize: false, enable_camera: false)" +
         sim_params + R"( }
  lio:
    type: lio_estimator
    trigger: imu
    inputs: { imu: sim.imu, lidar: sim.lidar }
    params: { )" +
         lio_params + R"( }
  path:
    type: trajectory_generator
    params: { start_time: 3.0, dwell: 3.0, waypoints: [)" +
         waypoints + R"(] }
  hold: { type: base_hold, inputs: { state: sim.ground_truth, reference: path.reference } }
  metrics:
    type: trajectory_metrics
    trigger: estimate
    inputs: { estimate: lio.state, ground_truth: sim.ground_truth }
)";
}
}  // namespace

TEST(LioPipeline, HoversWithMillimetreOneSecondErrorAndFlightDriftsLittle) {
  // 15 s hover, then one 30 m pass around the shed and back to the start.
  auto l =
      test::load_text(pipeline(45.0,
                               "0.1, 0.0, 1.45, 0.0,  0.1, 0.0, 1.45, 0.0,  0.1, -2.5, 1.5, 0.0,"
                               "8.5, -2.5, 1.8, 0.0,  8.5, 8.0, 2.0, 1.5708,  8.5, -2.5, 1.8, 0.0,"
                               "0.1, -2.5, 1.5, 0.0"));
  const RunResult r = l->run();
  ASSERT_EQ(r.status, RunStatus::kCompleted) << r.message;
  const auto& m = r.metrics;
  for (const auto& [k, v] : m) std::cout << k << " " << v << "\n";
  EXPECT_GT(m.at("distance_m"), 25.0);
  EXPECT_EQ(m.at("lio.nonfinite_dropped"), 0.0);
  EXPECT_EQ(m.at("lio.scans_dropped"), 0.0);
  EXPECT_GT(m.at("hover_windows"), 100.0);
  // Targets: 1 s relative error while hovering <= 1 cm (RMS), final drift <= 0.3 %.
  EXPECT_LT(m.at("hover_1s_error_rms_m"), 0.01);
  EXPECT_LT(m.at("final_drift_percent"), 0.3);
  // ATE <= 5 cm (measured 2.9 cm; ~9 cm before the gravity basis was made
  // smooth, docs/estimation.md).
  EXPECT_LT(m.at("ate_rmse_m"), 0.05);
}

TEST(LioPipeline, FlagsTheOpenFieldAsDegenerateWithoutDiverging) {
  // Out 30 m to the open corner, 3 s there, back.
  auto l =
      test::load_text(pipeline(50.0,
                               "0.1, 0.0, 1.45, 0.0,  0.1, -2.5, 1.5, 0.0,  -22.0, -24.0, 1.5, 0.0,"
                               "0.1, -2.5, 1.5, 0.0"));
  const RunResult r = l->run();
  ASSERT_EQ(r.status, RunStatus::kCompleted) << r.message;
  const auto& m = r.metrics;
  EXPECT_EQ(m.at("lio.nonfinite_dropped"), 0.0);
  // Flagged out there (scans with the weakest direction below the threshold)...
  EXPECT_GT(m.at("lio.degenerate_scans"), 50.0);
  EXPECT_GT(m.at("degenerate_samples"), 1000.0);
  // ...and the error stays bounded: under 1.5 % of the distance all along
  // (what grows out there is height, from the initial tilt, not x/y).
  EXPECT_GT(m.at("distance_m"), 40.0);
  EXPECT_LT(m.at("ate_max_m"), 0.015 * m.at("distance_m"));
  EXPECT_LT(m.at("max_yaw_error_deg"), 1.0);
}

TEST(LioPipeline, WeightingResidualsByThePlaneFitHalvesTheScanMatchingError) {
  // Ideal IMU (no noise, no bias), at rest on the stand for 1 s, then 19 s
  // of hover: what is left is the scan matching's own error. Planes fitted
  // across curved or broken patches (trunks, crowns, poles, edges) are off
  // for the points matched to them; counting those residuals for less
  // (plane_fit_noise) keeps the map from creeping (measured on seeds 1-3 of
  // a 30 s hover: ATE 2.2-2.8 cm unweighted, 0.8-1.2 cm weighted).
  auto hover = [](double plane_fit_noise) {
    auto l = test::load_text(pipeline(20.0, "0.1, 0.0, 1.45, 0.0,  0.1, 0.0, 1.45, 0.0",
                                      ", stand_time: 1.0, imu_noise_scale: 0.0, imu_bias_scale: 0.0",
                                      "plane_fit_noise: " + std::to_string(plane_fit_noise)));
    const RunResult r = l->run();
    EXPECT_EQ(r.status, RunStatus::kCompleted) << r.message;
    return r.metrics.at("ate_rmse_m");
  };
  const double plain = hover(0.0), weighted = hover(3.0);
  EXPECT_GT(plain, 0.015) << "the unweighted matching should show its bias here";
  EXPECT_LT(weighted, 0.6 * plain) << "plain " << plain;
}
