// The UMI relative rows and the training-sample windows.
#include <gtest/gtest.h>

#include "amflow/math/rotation.hpp"
#include "amflow/policy/representation.hpp"

using namespace amflow;
using namespace amflow::policy;

namespace {
Eigen::Isometry3d pose(double x, double y, double z, double roll, double pitch, double yaw) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = math::euler_zyx_to_rotation({roll, pitch, yaw});
  T.translation() = Eigen::Vector3d(x, y, z);
  return T;
}

// A demo whose sample k sits at x = k (obs) and x = k + 0.5 (action).
Demo line_demo(int T) {
  Demo d;
  d.height = d.width = 2;
  for (int k = 0; k < T; ++k) {
    d.rgb.insert(d.rgb.end(), 12, static_cast<std::uint8_t>(k));
    for (float v : {static_cast<float>(k), 0.f, 1.f}) d.eef_pos.push_back(v);
    for (float v : {1.f, 0.f, 0.f, 0.f, 1.f, 0.f}) d.eef_rot6d.push_back(v);
    d.gripper_width.push_back(0.02f + 0.001f * static_cast<float>(k));
    d.timestamp.push_back(0.1 * k);
    for (float v : {static_cast<float>(k) + 0.5f, 0.f, 1.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f, 0.03f})
      d.actions.push_back(v);
  }
  return d;
}
}  // namespace

TEST(Representation, RowOfTheCurrentPoseIsTheIdentity) {
  const auto T = pose(0.3, -0.2, 1.4, 0.1, -0.2, 0.7);
  float r[10];
  relative_row(T, T, 0.025, r);
  const float want[10] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0.025f};
  for (int k = 0; k < 10; ++k) EXPECT_NEAR(r[k], want[k], 1e-6) << k;
}

TEST(Representation, RelativePositionIsInTheCurrentEeFrame) {
  const auto C = pose(1, 2, 3, 0, 0, M_PI / 2);  // EE x axis along world y
  const auto P = pose(1, 3, 3, 0, 0, M_PI / 2);  // 1 m further along world y
  float r[10];
  relative_row(C, P, 0.0, r);
  // By hand: 1 m straight ahead (EE x), no rotation.
  EXPECT_NEAR(r[0], 1.0, 1e-6);
  EXPECT_NEAR(r[1], 0.0, 1e-6);
  EXPECT_NEAR(r[2], 0.0, 1e-6);
  EXPECT_NEAR(r[3], 1.0, 1e-6);
  EXPECT_NEAR(r[7], 1.0, 1e-6);
}

TEST(Representation, AbsolutePoseInvertsRelativeRow) {
  const auto C = pose(0.2, 0.1, 1.3, 0.3, 0.2, -0.4);
  const auto P = pose(0.5, -0.1, 1.1, -0.2, 0.4, 0.9);
  float r[10];
  relative_row(C, P, 0.031, r);
  double w = 0;
  const auto Q = absolute_pose(C, r, &w);
  EXPECT_NEAR((Q.translation() - P.translation()).norm(), 0.0, 1e-6);
  EXPECT_NEAR((Q.linear() - P.linear()).norm(), 0.0, 1e-6);
  EXPECT_NEAR(w, 0.031, 1e-7);
}

TEST(Representation, SampleWindowsClampAtBothEnds) {
  const Demo d = line_demo(5);
  float obs[2 * 10], act[4 * 10];
  std::size_t frames[2];
  make_sample(d, 0, 2, 4, obs, act, frames);
  EXPECT_EQ(frames[0], 0u);  // before the start: the first observation repeated
  EXPECT_EQ(frames[1], 0u);
  EXPECT_NEAR(obs[0], 0.0, 1e-6);
  make_sample(d, 3, 2, 4, obs, act, frames);
  EXPECT_EQ(frames[0], 2u);
  EXPECT_EQ(frames[1], 3u);
  EXPECT_NEAR(obs[0], -1.0, 1e-6);   // the previous pose is 1 m behind
  EXPECT_NEAR(obs[9], 0.022, 1e-6);  // with its own gripper width
  EXPECT_NEAR(act[0], 0.5, 1e-6);    // action 3 at x = 3.5, seen from x = 3
  EXPECT_NEAR(act[10], 1.5, 1e-6);   // action 4
  EXPECT_NEAR(act[20], 1.5, 1e-6);   // past the end: the last action held
  EXPECT_NEAR(act[30], 1.5, 1e-6);
  EXPECT_NEAR(act[39], 0.03, 1e-6);
}
