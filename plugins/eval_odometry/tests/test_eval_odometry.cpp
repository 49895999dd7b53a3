// The waypoint reference respects its limits and reaches its waypoints; the
// odometry metrics give the analytic numbers on constructed errors.
#include <gtest/gtest.h>

#include <cmath>

#include "amflow/math/rotation.hpp"
#include "odometry_metrics.hpp"
#include "waypoint_trajectory.hpp"

using namespace amflow::eval;

TEST(WaypointTrajectory, ReachesEachWaypointWithinTheSpeedLimit) {
  const WaypointTrajectory tr({0, 0, 1, 0, 10, 0, 1, 0, 10, 5, 2, 1.5}, 2.0, 0.5, 1.0, 0.0);
  EXPECT_NEAR(tr.length(), 10 + std::hypot(5.0, 1.0), 1e-12);
  double vmax = 0, wmax = 0;
  for (double t = 0; t < tr.end_time() + 1; t += 0.001) {
    const auto s = tr.sample(t);
    vmax = std::max(vmax, s.v.norm());
    wmax = std::max(wmax, std::abs(s.yaw_rate));
    // v is the derivative of p.
    const auto a = tr.sample(t - 1e-5), b = tr.sample(t + 1e-5);
    EXPECT_LT((s.v - (b.p - a.p) / 2e-5).norm(), 1e-4) << t;
  }
  EXPECT_NEAR(vmax, 2.0, 1e-3);
  EXPECT_LE(wmax, 0.5 + 1e-6);
  EXPECT_LT((tr.sample(tr.end_time()).p - Eigen::Vector3d(10, 5, 2)).norm(), 1e-12);
  EXPECT_LT((tr.sample(0.5).p - Eigen::Vector3d(0, 0, 1)).norm(), 1e-12);  // holds before start
}

TEST(WaypointTrajectory, RejectsMalformedWaypointsByName) {
  try {
    WaypointTrajectory({0, 0, 1, 0, 1, 1}, 1.0, 1.0, 0.0, 0.0);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("waypoints"), std::string::npos);
  }
}

TEST(OdometryMetrics, GiveTheAnalyticNumbersOnAConstructedError) {
  // 20 m straight at 1 m/s along x, then 5 s hover; the estimate has a
  // constant 3 cm offset in y plus a drift of 1% of the distance in x.
  std::vector<OdometrySample> s;
  for (int k = 0; k <= 2500; ++k) {
    const double t = k * 0.01;
    OdometrySample o;
    o.t = t;
    const double x = std::min(t, 20.0);
    o.p_gt = {x, 0, 1};
    o.v_gt = {t < 20 ? 1.0 : 0.0, 0, 0};
    o.p_est = {x * 1.01, 0.03, 1};
    o.eta_gt = {0, 0, 0};
    o.eta_est = {0.001, -0.002, 0.01};
    o.flags = (k % 4 == 0) ? 2u : 0u;
    s.push_back(o);
  }
  const OdometryReport r = evaluate_odometry(s, 10.0, 0.1);
  EXPECT_NEAR(r.distance, 20.0, 1e-9);
  EXPECT_NEAR(r.final_error, std::hypot(0.2, 0.03), 1e-9);
  EXPECT_NEAR(r.final_drift_percent, 100 * std::hypot(0.2, 0.03) / 20, 1e-9);
  // RPE over 10 m: the offset cancels; what remains is R^T (10.1, 0, 0) -
  // (10, 0, 0) with R the constant attitude error (every pair the same).
  const Eigen::Matrix3d R = amflow::math::euler_zyx_to_rotation({0.001, -0.002, 0.01});
  const double rpe =
      (R.transpose() * Eigen::Vector3d(10.1, 0, 0) - Eigen::Vector3d(10, 0, 0)).norm();
  EXPECT_NEAR(r.rpe_mean, rpe, 2e-3);  // pairs end at the first sample past 10 m
  EXPECT_GT(r.rpe_pairs, 40u);
  EXPECT_NEAR(r.max_roll_pitch_error, std::hypot(0.001, 0.002), 2e-5);
  EXPECT_NEAR(r.max_yaw_error, 0.01, 1e-9);
  EXPECT_GT(r.hover_windows, 30u);
  EXPECT_LT(r.hover_1s_max, 1e-9);  // a constant error while hovering is no relative error
  EXPECT_EQ(r.degenerate_samples, 626u);
  EXPECT_EQ(r.unreliable_samples, 0u);
}
