// Undistortion on synthetic motion with a known answer: a sensor turning at
// a constant rate while moving at constant velocity measures a room; after
// undistortion every point must be where the sensor at the scan's end sees it.
#include <gtest/gtest.h>

#include "amflow/lio/imu_propagation.hpp"
#include "amflow/lio/undistort.hpp"
#include "amflow/math/rotation.hpp"
#include "synthetic_scene.hpp"

using namespace amflow::lio;
using amflow::math::so3_exp;

TEST(Undistort, MovesEveryPointToTheScanEndUnderConstantVelocityAndRotation) {
  const test::Scene scene;
  const Eigen::Vector3d w(0.2, -0.3, 1.5), v(2.0, -0.5, 0.3);  // rad/s (body), m/s (world)
  const Eigen::Matrix3d R0 = so3_exp({0.05, -0.1, 0.4});
  const Eigen::Vector3d p0(0.5, 0.2, 2.0);
  const Eigen::Matrix3d R_IL = amflow::math::euler_zyx_to_rotation({M_PI, 0, 0});
  const Eigen::Vector3d t_IL(0.0, 0.0, -0.12);
  const double t0 = 100.0, T = 0.1;
  auto imu_pose = [&](double t, Eigen::Matrix3d* R, Eigen::Vector3d* p) {
    *R = R0 * so3_exp(w * (t - t0));
    *p = p0 + v * (t - t0);
  };
  // IMU at 200 Hz: gyro w, specific force R^T (0 - g); the propagation gives the segments.
  State x;
  x.R = R0;
  x.p = p0;
  x.v = v;
  ScanMotion motion;
  for (int k = 0; k <= 20; ++k) {
    const double t = t0 + k * 0.005;
    Eigen::Matrix3d R;
    Eigen::Vector3d p;
    imu_pose(t, &R, &p);
    const Eigen::Vector3d f = R.transpose() * (-x.g);
    motion.push(t, x, w, f);
    x = propagate_mean(x, w, f, 0.005);
  }
  // A scan of 5000 points over [t0, t0 + T], each measured at its own time.
  std::vector<Eigen::Vector3f> pts;
  std::vector<float> off;
  std::vector<Eigen::Vector3d> world;
  std::mt19937 rng(8);
  std::normal_distribution<double> n(0, 1);
  for (int i = 0; i < 5000; ++i) {
    const double t = t0 + T * i / 4999.0;
    Eigen::Matrix3d R;
    Eigen::Vector3d p;
    imu_pose(t, &R, &p);
    const Eigen::Matrix3d Rw = R * R_IL;
    const Eigen::Vector3d o = R * t_IL + p,
                          d = Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
    const double r = scene.ray(o, Rw * d);
    pts.push_back((d * r).cast<float>());
    off.push_back(static_cast<float>(t - t0));
    world.push_back(o + r * Rw * d);
  }
  std::vector<Eigen::Vector3f> out;
  undistort(pts, off, t0, t0 + T, motion, R_IL, t_IL, out);
  Eigen::Matrix3d Re;
  Eigen::Vector3d pe;
  imu_pose(t0 + T, &Re, &pe);
  const Eigen::Matrix3d Rw_end = Re * R_IL;
  const Eigen::Vector3d o_end = Re * t_IL + pe;
  double max_err = 0.0, max_raw = 0.0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const Eigen::Vector3d expect = Rw_end.transpose() * (world[i] - o_end);
    max_err = std::max(max_err, (out[i].cast<double>() - expect).norm());
    max_raw = std::max(max_raw, (pts[i].cast<double>() - expect).norm());
  }
  EXPECT_GT(max_raw, 0.5);   // the distortion is real: ~0.15 rad over the scan at ~10 m
  EXPECT_LT(max_err, 2e-3);  // float storage and the 20 us pose reuse
}
