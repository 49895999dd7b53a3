#pragma once
/// @file
/// Odometry accuracy against ground truth in the same world frame (no
/// alignment: the estimator is told the start pose, so any offset is its
/// error): ATE, RPE per distance, final drift, attitude error, short-term
/// error while hovering, flag counts. Plain class, no engine code.

#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace amflow::eval {

struct OdometrySample {
  double t = 0.0;
  Eigen::Vector3d p_est, p_gt;      ///< world, m
  Eigen::Vector3d eta_est, eta_gt;  ///< (roll, pitch, yaw), ZYX, rad
  Eigen::Vector3d v_gt;             ///< world, m/s
  std::uint32_t flags = 0;          ///< BaseState flags of the estimate
};

struct OdometryReport {
  std::size_t samples = 0;
  double ate_rmse = 0.0, ate_max = 0.0;  ///< m
  double distance = 0.0;                 ///< m travelled (ground truth)
  double final_error = 0.0;              ///< m
  double final_drift_percent = 0.0;      ///< final_error / distance * 100
  /// Relative pose error over `rpe_distance` m of travel: mean and max of
  /// the translation error of the relative pose (gt_i^-1 gt_j vs est_i^-1 est_j), m.
  double rpe_mean = 0.0, rpe_max = 0.0;
  std::size_t rpe_pairs = 0;
  double max_roll_pitch_error = 0.0;  ///< rad
  double max_yaw_error = 0.0;         ///< rad
  /// While hovering (|v_gt| < hover_speed over the window): error of the
  /// 1 s displacement, RMS and max, m; windows counted.
  double hover_1s_rms = 0.0, hover_1s_max = 0.0;
  std::size_t hover_windows = 0;
  std::size_t degenerate_samples = 0, unreliable_samples = 0;
};

/// Computes the report from samples in time order.
OdometryReport evaluate_odometry(const std::vector<OdometrySample>& s, double rpe_distance = 10.0,
                                 double hover_speed = 0.1);

}  // namespace amflow::eval
