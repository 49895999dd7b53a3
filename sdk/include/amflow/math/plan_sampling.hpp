#pragma once
/// @file
/// Sampling an end-effector plan (a timestamped chunk of EE poses) at any
/// time: the rate transition between a ~10 Hz policy and a 100 Hz+ controller.

#include <Eigen/Geometry>

#include "amflow/msgs/ee_plan.hpp"

namespace amflow::math {

/// An end-effector target at one instant.
struct EeTarget {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();               ///< world, m
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  ///< world_R_ee
  double gripper_width = 0.0;                                       ///< m
  bool valid = false;  ///< false if the plan has no waypoint
  bool held = false;   ///< t is after the last waypoint: the last one is held (stale plan)
};

/// The plan's target at time `t`: piecewise linear in position and gripper
/// width, spherical-linear (shortest arc) in orientation, between the two
/// waypoints around `t`; the first waypoint before the plan starts and the
/// last after it ends (a stale plan holds its last pose).
/// @note real-time safe: no allocation.
inline EeTarget sample_plan(const msgs::EePlan& plan, Time t) {
  EeTarget out;
  const auto& w = plan.waypoints;
  if (w.empty()) return out;
  out.valid = true;
  auto set = [&](const msgs::EeWaypoint& p) {
    out.position = p.position;
    out.orientation = p.orientation.normalized();
    out.gripper_width = p.gripper_width;
  };
  if (t <= w.front().t) {
    set(w.front());
    return out;
  }
  if (t >= w.back().t) {
    set(w.back());
    out.held = t > w.back().t;
    return out;
  }
  // Waypoints are few (8 to 16): a linear scan beats a binary search.
  std::size_t i = 1;
  while (w[i].t < t) ++i;
  const auto& a = w[i - 1];
  const auto& b = w[i];
  const double span = static_cast<double>((b.t - a.t).ns);
  const double s = span > 0 ? static_cast<double>((t - a.t).ns) / span : 1.0;
  out.position = (1.0 - s) * a.position + s * b.position;
  out.gripper_width = (1.0 - s) * a.gripper_width + s * b.gripper_width;
  out.orientation = a.orientation.normalized().slerp(s, b.orientation.normalized());
  return out;
}

}  // namespace amflow::math
