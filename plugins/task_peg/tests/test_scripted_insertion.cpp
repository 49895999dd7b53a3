#include <gtest/gtest.h>

#include "amflow/task/metrics.hpp"
#include "scripted_insertion.hpp"

#include <Eigen/Geometry>

using namespace amflow::task;

namespace {
Eigen::Isometry3d hole() {
  Eigen::Isometry3d H = Eigen::Isometry3d::Identity();
  H.translation() = Eigen::Vector3d(1.2, 0.1, 1.3);
  H.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return H;
}
}  // namespace

TEST(MinJerk, HasZeroSlopeAndCurvatureAtTheEnds) {
  EXPECT_DOUBLE_EQ(min_jerk(0), 0);
  EXPECT_DOUBLE_EQ(min_jerk(1), 1);
  EXPECT_DOUBLE_EQ(min_jerk(0.5), 0.5);
  const double h = 1e-4;
  EXPECT_NEAR((min_jerk(h) - min_jerk(0)) / h, 0.0, 1e-6);
  EXPECT_NEAR((min_jerk(1) - min_jerk(1 - h)) / h, 0.0, 1e-6);
  EXPECT_NEAR((min_jerk(0.5 + h) - min_jerk(0.5 - h)) / (2 * h), 1.875, 1e-6);  // 30/16
}

TEST(InsertionPath, PutsTheToolTipOnTheHoleAxisAtStandoffThenDepth) {
  InsertionPathParams p;
  Eigen::Isometry3d start = Eigen::Isometry3d::Identity();
  start.translation() = Eigen::Vector3d(0.4, -0.2, 1.1);
  const Eigen::Vector3d tool(0.18, 0, 0);
  const InsertionPath path(p, 2.0, start, tool, hole());
  const Eigen::Vector3d axis = hole().linear().col(0);
  const Eigen::Vector3d tip_pre = path.pre_insert() * tool;
  EXPECT_TRUE(tip_pre.isApprox(hole().translation() - p.standoff * axis, 1e-12));
  EXPECT_TRUE(path.pre_insert().linear().isApprox(hole().linear(), 1e-12));
  const Eigen::Vector3d tip_end = path.final_pose() * tool;
  EXPECT_TRUE(tip_end.isApprox(hole().translation() + p.depth * axis, 1e-12));
  // Starts where the EE was, holds before inserting, ends at the final pose.
  EXPECT_TRUE(path.at(2.0).translation().isApprox(start.translation()));
  EXPECT_TRUE(path.at(2.0 + p.start_delay).translation().isApprox(start.translation()));
  const double t_ins = path.end_time() - (p.standoff + p.depth) / p.insert_speed;
  EXPECT_TRUE(path.at(t_ins - 0.5 * p.hold_time).translation().isApprox(path.pre_insert().translation()));
  EXPECT_TRUE(path.at(path.end_time() + 5).translation().isApprox(path.final_pose().translation()));
  // During the insertion the tip moves along the axis at insert_speed.
  const Eigen::Vector3d a = path.at(t_ins + 0.5) * tool, b = path.at(t_ins + 1.5) * tool;
  EXPECT_TRUE((b - a).isApprox(p.insert_speed * axis, 1e-12));
}

TEST(Tilt, IsTheAngleOfTheBodyZAxisToTheVerticalEvenPastNinetyDegrees) {
  // Independent reference: rotate e3 by R = Rz(yaw) Ry(pitch) Rx(roll) and
  // measure its angle to the vertical.
  for (const Eigen::Vector3d& eta : {Eigen::Vector3d(0.3, -0.2, 1.0), Eigen::Vector3d(0, 0, 2.0),
                                    Eigen::Vector3d(2.5, 0.1, -0.4), Eigen::Vector3d(0.7, 1.4, 0)}) {
    const Eigen::Matrix3d R = (Eigen::AngleAxisd(eta.z(), Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(eta.y(), Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(eta.x(), Eigen::Vector3d::UnitX()))
                                  .toRotationMatrix();
    const double ref = std::acos((R * Eigen::Vector3d::UnitZ()).dot(Eigen::Vector3d::UnitZ()));
    EXPECT_NEAR(amflow::task::tilt_from_euler(eta), ref, 1e-12) << eta.transpose();
  }
  // Upside down by roll = 170 degrees: 170 degrees of tilt (the paper's
  // sqrt(roll^2 + pitch^2) agrees here, but not for combined angles).
  EXPECT_NEAR(amflow::task::tilt_from_euler({170 * M_PI / 180, 0, 0}) * 180 / M_PI, 170.0, 1e-9);
}
