#pragma once
/// @file
/// Plane fit of a few neighbour points by PCA: the normal is the eigenvector
/// of the smallest eigenvalue of their covariance.

#include <Eigen/Core>

namespace amflow::lio {

/// n . x + d = 0 with |n| = 1.
struct Plane {
  Eigen::Vector3d n = Eigen::Vector3d::UnitZ();
  double d = 0.0;
  double max_distance = 0.0;  ///< largest |n . x_i + d| over the fitted points, m
  double mean_sq_distance = 0.0;  ///< mean of (n . x_i + d)^2 over the fitted points, m^2
  bool valid = false;
  double distance(const Eigen::Vector3d& x) const { return n.dot(x) + d; }
};

/// Fits a plane to `count` points (>= 3). Valid when every point lies within
/// `max_point_distance` of it (FAST-LIO2's check, 0.1 m there) and the
/// points are not collinear (second eigenvalue > 1e-6 m^2).
/// @note real-time safe.
Plane fit_plane(const Eigen::Vector3f* points, int count, double max_point_distance);

}  // namespace amflow::lio
