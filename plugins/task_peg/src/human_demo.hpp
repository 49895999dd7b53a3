#pragma once
/// @file
/// A scripted, human-like peg-in-hole demonstrator for the handheld UMI
/// device: a reaction delay, a bowed minimum-jerk reach toward a pre-insert
/// pose that is aimed by eye (so slightly off), a visual correction onto the
/// hole axis, a short hold, a minimum-jerk push along the axis, and a small
/// hand tremor throughout. Every choice is drawn from the run's generator, so
/// no two seeds give the same motion. Plain class, no engine code.

#include <Eigen/Geometry>
#include <array>

#include "amflow/rng.hpp"

namespace amflow::task {

/// Uniform ranges [min, max] of the demonstrator's variability.
struct HumanDemoParams {
  double delay_min = 0.3, delay_max = 0.8;          ///< s before moving (reaction time)
  double standoff_min = 0.07, standoff_max = 0.13;  ///< m: tool tip in front of the face, aimed
  double speed_min = 0.12, speed_max = 0.22;        ///< m/s mean reach speed
  double min_reach_time = 1.5;                      ///< s: the reach never takes less
  double bow_max = 0.06;                            ///< m: sideways bow of the reach at mid-way
  double aim_sigma = 0.008;                   ///< m: aiming error across the hole axis (each axis)
  double aim_sigma_axial = 0.015;             ///< m: aiming error along the axis
  double aim_angle_sigma = 0.05;              ///< rad: aiming error of the orientation (each axis)
  double align_min = 0.6, align_max = 1.2;    ///< s: the visual correction
  double hold_min = 0.2, hold_max = 0.6;      ///< s at the pre-insert pose
  double depth_min = 0.04, depth_max = 0.06;  ///< m: final tip depth past the face
  double insert_speed_min = 0.03, insert_speed_max = 0.06;  ///< m/s mean push speed
  double tremor = 0.0015;            ///< m: tremor amplitude per axis while reaching
  double tremor_angle = 0.005;       ///< rad: angular tremor amplitude per axis
  double tremor_insert_scale = 0.4;  ///< tremor factor while pushing (a steadier hand in contact)
  /// Unintended slow wander of the hand (0.2-0.8 Hz, three sinusoids per
  /// axis) while reaching, fading out over the visual correction: the
  /// device leaves the path the person means, and the person's intended
  /// path (intended(), recorded as the action) brings it back -- corrective
  /// labels, as DART's injected noise gives. 0: none (and no extra draws).
  double wobble = 0.0;        ///< m, amplitude per axis
  double wobble_angle = 0.0;  ///< rad, amplitude per axis
};

class HumanDemonstration {
 public:
  /// @param rng          draws every random choice (in a fixed order)
  /// @param t0           start time, s
  /// @param ee_start     world_T_ee at t0
  /// @param tool_offset  tool tip in the EE frame, m
  /// @param hole_frame   world_T_hole: origin on the face, x into the wall
  HumanDemonstration(const HumanDemoParams& p, Rng& rng, double t0,
                     const Eigen::Isometry3d& ee_start, const Eigen::Vector3d& tool_offset,
                     const Eigen::Isometry3d& hole_frame);

  /// Where the hand moves the device at time t (s): the intended pose with
  /// the wobble.
  Eigen::Isometry3d at(double t) const;
  /// Where the person means the device to be at time t (s): nominal path
  /// and tremor, without the wobble.
  Eigen::Isometry3d intended(double t) const;
  /// When the push ends (the pose is held afterwards).
  double end_time() const { return t_insert_end_; }
  const Eigen::Isometry3d& aimed_pose() const { return aimed_; }
  const Eigen::Isometry3d& pre_insert() const { return pre_; }
  const Eigen::Isometry3d& final_pose() const { return final_; }

 private:
  Eigen::Isometry3d nominal(double t) const;
  Eigen::Isometry3d start_, aimed_, pre_, final_;
  Eigen::Vector3d bow_ = Eigen::Vector3d::Zero();
  double t0_, t_reach_, t_reach_end_, t_align_end_, t_insert_start_, t_insert_end_;
  // Tremor: three sinusoids per axis (x, y, z, rx, ry, rz).
  std::array<std::array<double, 3>, 6> freq_{}, phase_{};
  double tremor_ = 0.0, tremor_angle_ = 0.0, insert_scale_ = 1.0;
  std::array<std::array<double, 3>, 6> wobble_freq_{}, wobble_phase_{};
  double wobble_ = 0.0, wobble_angle_ = 0.0;
};

}  // namespace amflow::task
