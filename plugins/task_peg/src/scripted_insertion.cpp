#include "scripted_insertion.hpp"

#include <algorithm>
#include <cmath>

namespace amflow::task {

double min_jerk(double s) {
  s = std::clamp(s, 0.0, 1.0);
  return s * s * s * (10.0 + s * (-15.0 + 6.0 * s));
}

InsertionPath::InsertionPath(const InsertionPathParams& p, double t0,
                             const Eigen::Isometry3d& ee_start, const Eigen::Vector3d& tool_offset,
                             const Eigen::Isometry3d& hole_frame)
    : start_(ee_start), t0_(t0) {
  // Aligned with the hole: the EE frame equals the hole frame (EE x along
  // the tool, into the wall). Place the EE so that the tool tip sits on the
  // axis `standoff` in front of the face, then `depth` past it.
  const Eigen::Matrix3d R = hole_frame.linear();
  const Eigen::Vector3d axis = R.col(0);
  auto ee_for_tip = [&](const Eigen::Vector3d& tip) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = R;
    T.translation() = tip - R * tool_offset;
    return T;
  };
  pre_ = ee_for_tip(hole_frame.translation() - p.standoff * axis);
  final_ = ee_for_tip(hole_frame.translation() + p.depth * axis);
  const double dist = (pre_.translation() - start_.translation()).norm();
  const double t_move = std::max(p.min_approach_time, dist / p.approach_speed);
  const double t_move_start = t0_ + p.start_delay;
  t_move_end_ = t_move_start + t_move;
  t_insert_start_ = t_move_end_ + p.hold_time;
  t_insert_end_ = t_insert_start_ + (p.standoff + p.depth) / p.insert_speed;
  t0_ = t_move_start;
}

Eigen::Isometry3d InsertionPath::at(double t) const {
  if (t <= t0_) return start_;
  if (t < t_move_end_) {
    const double s = min_jerk((t - t0_) / (t_move_end_ - t0_));
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = (1 - s) * start_.translation() + s * pre_.translation();
    T.linear() = Eigen::Quaterniond(start_.linear())
                     .slerp(s, Eigen::Quaterniond(pre_.linear()))
                     .toRotationMatrix();
    return T;
  }
  if (t < t_insert_start_) return pre_;
  if (t < t_insert_end_) {
    const double s = (t - t_insert_start_) / (t_insert_end_ - t_insert_start_);
    Eigen::Isometry3d T = pre_;
    T.translation() = (1 - s) * pre_.translation() + s * final_.translation();
    return T;
  }
  return final_;
}

}  // namespace amflow::task
