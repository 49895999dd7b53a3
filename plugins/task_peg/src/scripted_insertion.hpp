#pragma once
/// @file
/// The scripted approach-and-insert path for peg-in-hole, computed from the
/// true hole frame: what a controller is exercised with before a learned
/// policy exists. Plain class, no engine code.

#include <Eigen/Geometry>

namespace amflow::task {

struct InsertionPathParams {
  double standoff = 0.12;          ///< m: tool tip in front of the hole face at the pre-insert pose
  double depth = 0.05;             ///< m: final tool-tip depth past the hole face
  double approach_speed = 0.15;    ///< m/s, mean speed of the approach segment
  double insert_speed = 0.03;      ///< m/s along the hole axis
  double min_approach_time = 2.0;  ///< s: the approach never takes less
  double hold_time = 1.0;          ///< s at the pre-insert pose before inserting
  double start_delay = 0.5;        ///< s before moving
};

/// A time-parameterised EE path: min-jerk approach from the start pose to
/// the pre-insert pose (tool on the hole axis, aligned, `standoff` in front),
/// a hold, a constant-speed insertion along the axis, then a hold.
class InsertionPath {
 public:
  /// @param ee_start     world_T_ee at t0
  /// @param tool_offset  tool tip in the EE frame, m
  /// @param hole_frame   world_T_hole: origin on the face, x into the wall
  InsertionPath(const InsertionPathParams& p, double t0, const Eigen::Isometry3d& ee_start,
                const Eigen::Vector3d& tool_offset, const Eigen::Isometry3d& hole_frame);

  /// world_T_ee at time t (s, same clock as t0).
  Eigen::Isometry3d at(double t) const;
  /// When the insertion ends.
  double end_time() const { return t_insert_end_; }
  /// The EE pose at the pre-insert point and at the end.
  const Eigen::Isometry3d& pre_insert() const { return pre_; }
  const Eigen::Isometry3d& final_pose() const { return final_; }

 private:
  Eigen::Isometry3d start_, pre_, final_;
  double t0_, t_move_end_, t_insert_start_, t_insert_end_;
};

/// Min-jerk blend 10 s^3 - 15 s^4 + 6 s^5 of s in [0, 1] (zero velocity and
/// acceleration at both ends).
double min_jerk(double s);

}  // namespace amflow::task
