#pragma once
/// @file
/// Task metrics: insertion success and the paper's rho_ee and U_tilt
/// ("Experimental Setup").

#include <Eigen/Core>
#include <cstddef>

namespace amflow::task {

/// Success: the stick tip is deeper than `success_depth` past the hole's
/// front plane (along `axis`) while within the hole radius of its axis.
class InsertionDetector {
 public:
  /// @param center  hole centre on the front face, world, m
  /// @param axis    unit hole axis pointing into the wall, world
  /// @param hole_radius  m
  /// @param success_depth  m past the front face
  InsertionDetector(const Eigen::Vector3d& center, const Eigen::Vector3d& axis, double hole_radius,
                    double success_depth);
  /// Depth of `tip` past the front plane, m (negative in front of the wall).
  double depth(const Eigen::Vector3d& tip) const;
  /// Distance of `tip` from the hole axis, m.
  double radial(const Eigen::Vector3d& tip) const;
  /// Is `tip` inserted now.
  bool inserted(const Eigen::Vector3d& tip) const;
  /// Feeds one sample; success latches once inserted.
  void update(const Eigen::Vector3d& tip) { success_ = success_ || inserted(tip); }
  bool success() const { return success_; }

 private:
  Eigen::Vector3d c_, n_;
  double r_, depth_;
  bool success_ = false;
};

/// The base's tilt: the angle between its z axis and the vertical, rad, from
/// ZYX Euler angles (roll, pitch, yaw): acos(cos(roll) cos(pitch)). Unlike
/// sqrt(roll^2 + pitch^2) it stays a tilt past 90 degrees (a flip).
double tilt_from_euler(const Eigen::Vector3d& eta);

/// Accumulates the paper's metrics over a rollout:
///   rho_ee = (1/N) sum_t |p_ee(t) - p_ee_des(t)| / L_arm
///   U_tilt = max_t sqrt(roll(t)^2 + pitch(t)^2), in degrees
class TaskMetrics {
 public:
  /// @param arm_length L_arm, m (amflow::arm::default_arm().reach())
  explicit TaskMetrics(double arm_length);
  /// One timestep: EE position and its reference (world, m), base ZYX
  /// angles (roll, pitch, yaw), rad.
  void add(const Eigen::Vector3d& p_ee, const Eigen::Vector3d& p_ee_des,
           const Eigen::Vector3d& eta);
  double rho_ee() const;      ///< dimensionless; 0 if no sample
  double u_tilt_deg() const;  ///< degrees
  std::size_t samples() const { return n_; }

 private:
  double l_arm_;
  double sum_ = 0.0;
  double max_tilt_ = 0.0;
  std::size_t n_ = 0;
};

}  // namespace amflow::task
