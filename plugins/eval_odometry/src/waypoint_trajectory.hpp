#pragma once
/// @file
/// A base reference through waypoints (x, y, z, yaw): one minimum-jerk
/// segment per leg, stopping at each waypoint, each leg as short as the
/// speed and yaw-rate limits allow (a min-jerk leg peaks at 1.875 x its
/// mean rate). Plain class, no engine code.

#include <Eigen/Core>
#include <vector>

namespace amflow::eval {

struct TrajectorySample {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();  ///< world, m
  Eigen::Vector3d v = Eigen::Vector3d::Zero();  ///< world, m/s
  double yaw = 0.0, yaw_rate = 0.0;             ///< rad, rad/s
};

class WaypointTrajectory {
 public:
  /// `waypoints`: 4 numbers each (x, y, z in m, yaw in rad); the first is
  /// the start. Holds the start until `start_time`, then flies the legs,
  /// pausing `dwell` s at each waypoint. @throws std::invalid_argument
  /// naming the problem (size not a multiple of 4, fewer than 2 waypoints,
  /// non-positive limits).
  WaypointTrajectory(const std::vector<double>& waypoints, double max_speed, double max_yaw_rate,
                     double start_time, double dwell);
  TrajectorySample sample(double t) const;
  double end_time() const { return times_.back(); }
  /// Path length of the legs, m.
  double length() const { return length_; }

 private:
  struct Wp {
    Eigen::Vector3d p;
    double yaw;
  };
  std::vector<Wp> wp_;
  std::vector<double> times_;  // leg i flies from times_[2i] to times_[2i+1], dwell after
  double length_ = 0.0;
};

}  // namespace amflow::eval
