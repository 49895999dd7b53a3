// The mocap + IMU filter on synthetic motion with a known answer, and the
// node against the simulator's ground truth through the engine.
#include <gtest/gtest.h>

#include <cmath>

#include "amflow/math/rotation.hpp"
#include "amflow/rng.hpp"
#include "mocap_imu_filter.hpp"
#include "test_support.hpp"

using namespace amflow;
using estimation::MocapImuFilter;

TEST(MocapImuFilter, TracksASinusoidWithBiasedNoisyImuAndLateMocap) {
  // Truth: p(t) = (A sin wt, 0, 1), yaw(t) = 0.3 sin(0.5 t); the IMU has a
  // 0.1 m/s^2 and 0.01 rad/s bias and white noise; mocap at 100 Hz, 10 ms late.
  const double A = 0.5, w = 1.2, g = 9.81;
  Rng rng(1);
  MocapImuFilter f;
  struct Pending {
    Time stamp, due;
    Eigen::Vector3d p;
    Eigen::Quaterniond q;
  };
  std::vector<Pending> queue;
  double max_p = 0, max_v = 0, max_att = 0;
  for (int k = 0; k <= 200 * 20; ++k) {
    const double t = k / 200.0;
    const Time now = Time::from_seconds(t);
    const double yaw = 0.3 * std::sin(0.5 * t), yaw_rate = 0.15 * std::cos(0.5 * t);
    const Eigen::Matrix3d R = math::euler_zyx_to_rotation({0, 0, yaw});
    const Eigen::Vector3d p(A * std::sin(w * t), 0, 1), v(A * w * std::cos(w * t), 0, 0);
    const Eigen::Vector3d a(-A * w * w * std::sin(w * t), 0, 0);
    if (k % 2 == 0) queue.push_back({now, now + Time::from_seconds(0.01), p, Eigen::Quaterniond(R)});
    while (!queue.empty() && queue.front().due <= now) {
      f.mocap(queue.front().stamp, queue.front().p, queue.front().q);
      queue.erase(queue.begin());
    }
    const Eigen::Vector3d gyro = Eigen::Vector3d(0, 0, yaw_rate) + Eigen::Vector3d::Constant(0.01) +
                                 Eigen::Vector3d(rng.normal(0, 0.003), rng.normal(0, 0.003), rng.normal(0, 0.003));
    const Eigen::Vector3d accel = R.transpose() * (a + Eigen::Vector3d(0, 0, g)) + Eigen::Vector3d::Constant(0.1) +
                                  Eigen::Vector3d(rng.normal(0, 0.02), rng.normal(0, 0.02), rng.normal(0, 0.02));
    f.imu(now, gyro, accel);
    if (t > 5.0) {  // after convergence
      const auto& x = f.estimate();
      max_p = std::max(max_p, (x.p - p).norm());
      max_v = std::max(max_v, (x.v - v).norm());
      max_att = std::max(max_att, math::so3_log(x.R.transpose() * R).norm());
    }
  }
  EXPECT_LT(max_p, 0.003);
  EXPECT_LT(max_v, 0.03);
  EXPECT_LT(max_att * 180 / M_PI, 0.1);
  EXPECT_NEAR(f.gyro_bias().z(), 0.01, 0.003);
}

TEST(MocapEstimatorNode, FollowsTheSimulatorsGroundTruth) {
  auto l = test::load_text(R"(amflow: 2
plugins: [sim_mujoco, estimator_mocap, task_peg, controller_wbmpc]
clock: { duration: 6.0, seed: 3 }
nodes:
  sim: { type: mujoco_sim, params: { enable_lidar: false, enable_camera: false }, inputs: { command: controller.command } }
  est: { type: mocap_estimator, trigger: imu, inputs: { imu: sim.imu, mocap: sim.mocap } }
  reference: { type: scripted_insertion, inputs: { task: sim.task, ee_pose: sim.ee_pose } }
  controller: { type: wbmpc, inputs: { state: est.state, joints: sim.joints, ee_reference: reference.ee_plan } }
record: [est.state, sim.ground_truth]
)");
  const RunResult r = l->run();
  ASSERT_EQ(r.status, RunStatus::kCompleted) << r.message;
  const Series* est = nullptr;
  const Series* gt = nullptr;
  for (const auto& s : l->recorder.series()) (s->topic == "est.state" ? est : gt) = s.get();
  ASSERT_TRUE(est && gt);
  // Both at 200 Hz: compare samples with the same stamp after 1 s.
  const std::size_t nc = est->columns.size();
  double max_p = 0, max_v = 0, max_tilt = 0;
  std::size_t j = 0, compared = 0;
  for (std::size_t i = 0; i < est->rows(); ++i) {
    while (j < gt->rows() && gt->t[j] < est->t[i] - 1e-9) ++j;
    if (j >= gt->rows() || std::abs(gt->t[j] - est->t[i]) > 1e-9 || est->t[i] < 1.0) continue;
    auto e = [&](const Series* s, std::size_t row, std::size_t c) { return s->values[row * nc + c]; };
    max_p = std::max(max_p, std::hypot(e(est, i, 0) - e(gt, j, 0), e(est, i, 1) - e(gt, j, 1), e(est, i, 2) - e(gt, j, 2)));
    max_v = std::max(max_v, std::hypot(e(est, i, 3) - e(gt, j, 3), e(est, i, 4) - e(gt, j, 4), e(est, i, 5) - e(gt, j, 5)));
    max_tilt = std::max(max_tilt, std::hypot(e(est, i, 6) - e(gt, j, 6), e(est, i, 7) - e(gt, j, 7)));
    ++compared;
  }
  EXPECT_GT(compared, 900u);
  EXPECT_LT(max_p, 0.003);
  EXPECT_LT(max_v, 0.02);
  EXPECT_LT(max_tilt * 180 / M_PI, 0.3);
  EXPECT_EQ(r.metrics.at("est.unreliable_samples"), 0.0);
}
