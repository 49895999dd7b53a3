#pragma once
/// @file
/// Per-point motion undistortion (FAST-LIO2's backward propagation): each
/// point, measured at its own time within the scan, is moved into the
/// LiDAR frame at the scan's end with the IMU trajectory over the scan.

#include <Eigen/Core>
#include <vector>

#include "amflow/lio/state.hpp"

namespace amflow::lio {

/// The IMU pose over a scan, piecewise: from `t` on, rotation advances at
/// `omega` (body, bias removed) and position with v + a_world tau.
struct MotionSegment {
  double t = 0.0;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
  Eigen::Vector3d a = Eigen::Vector3d::Zero();      ///< world, gravity included
  Eigen::Vector3d omega = Eigen::Vector3d::Zero();  ///< body
};

class ScanMotion {
 public:
  void clear() { seg_.clear(); }
  void reserve(std::size_t n) { seg_.reserve(n); }
  /// Appends a segment starting at x (at time t) under the IMU sample
  /// (gyro, accel); segments must come in increasing time.
  void push(double t, const State& x, const Eigen::Vector3d& gyro, const Eigen::Vector3d& accel);
  bool empty() const { return seg_.empty(); }
  const std::vector<MotionSegment>& segments() const { return seg_; }
  /// The IMU pose at time t (before the first segment: extrapolated from it).
  void pose_at(double t, Eigen::Matrix3d* R, Eigen::Vector3d* p) const;

 private:
  std::vector<MotionSegment> seg_;
};

/// Moves points measured at `t_scan + offsets[i]` (LiDAR frame at their
/// time) into the LiDAR frame at `t_end` through the trajectory `motion`
/// and the extrinsic (R_IL, t_IL): p_end = T_IL^-1 T_end^-1 T(t_i) T_IL p_i.
/// `out` is resized to `in`. @note real-time safe once `out` has capacity.
void undistort(const std::vector<Eigen::Vector3f>& in, const std::vector<float>& offsets,
               double t_scan, double t_end, const ScanMotion& motion, const Eigen::Matrix3d& R_IL,
               const Eigen::Vector3d& t_IL, std::vector<Eigen::Vector3f>& out);

}  // namespace amflow::lio
