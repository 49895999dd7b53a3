#pragma once
/// @file
/// Scan-to-map matching: point-to-plane residuals against the voxel map and
/// the iterated error-state Kalman filter update that uses them (FAST-LIO2,
/// Xu et al. 2022, eq. 18-20, written here from the equations).

#include <Eigen/Core>
#include <vector>

#include "amflow/lio/plane_fit.hpp"
#include "amflow/lio/state.hpp"
#include "amflow/lio/voxel_map.hpp"

namespace amflow::lio {

struct MatchOptions {
  int num_neighbours = 5;               ///< k of the k-NN plane fit
  double max_neighbour_distance = 1.0;  ///< m, k-NN search radius
  double plane_threshold = 0.1;         ///< m, every neighbour within this of the plane
  double max_residual = 0.5;            ///< m, larger point-to-plane distances are outliers
  double point_noise = 0.03;            ///< m, std of one residual on an exact plane
  /// Each residual's variance is point_noise^2 + plane_fit_noise * (the mean
  /// squared distance of its neighbours from their fitted plane): a plane
  /// fitted across a curved patch (a trunk, a pole, a crown) is biased for
  /// a point elsewhere on that patch, and counts for less. 0: every matched
  /// point counts the same, as in FAST-LIO2. 3 (default) halves the hover
  /// error with an ideal IMU and the flights' ATE with the realistic one
  /// (docs/estimation.md).
  double plane_fit_noise = 3.0;
  int max_iterations = 4;
  double convergence = 1e-3;  ///< stop when every |dx| entry (rad, m, m/s) is below
  int min_matched_points = 50;
  /// Degenerate when the smallest eigenvalue of the pose information is
  /// below this (units: points' worth of unit-normal constraint; see below).
  double degeneracy_threshold = 2.0;
  bool estimate_extrinsic = false;
};

/// What one update did.
struct UpdateSummary {
  int iterations = 0;
  bool converged = false;
  int matched = 0;            ///< points with a valid plane in the last iteration
  bool applied = false;       ///< false: too few points, the prior was kept
  double rms_residual = 0.0;  ///< m, last iteration
  /// Eigenvalues (ascending) of J^T J of the 6 pose directions, J's rotation
  /// columns divided by the RMS point range rho (a rotation dtheta moves a
  /// point at rho by rho dtheta): comparable to the translation ones, which
  /// are sum(n n^T) over the matched unit normals.
  Eigen::Matrix<double, 6, 1> eigenvalues = Eigen::Matrix<double, 6, 1>::Zero();
  double min_eigenvalue = 0.0;
  bool degenerate = false;
};

/// The weight (<= 1) of a point-to-plane residual relative to one on an
/// exact plane: point_noise^2 / (point_noise^2 + plane_fit_noise *
/// plane.mean_sq_distance). @note real-time safe.
double residual_weight(const Plane& plane, const MatchOptions& o);

/// Accumulates H^T H and H^T r of the point-to-plane residuals of LiDAR
/// points `pts` (LiDAR frame) at the state x, without storing H.
class PointToPlane {
 public:
  /// Returns the number of matched points. `HtH` and `Htr` are over the
  /// first `cols` error-state entries (6: pose; 12: pose and extrinsic),
  /// each residual weighted by residual_weight() (not yet by 1 /
  /// point_noise^2); `sum_r2` the unweighted squared residual sum;
  /// `pose_info` J^T J of the pose, unweighted (matched unit normals), with
  /// the rotation columns scaled as in UpdateSummary.
  /// @note real-time safe.
  int linearize(const State& x, const std::vector<Eigen::Vector3f>& pts, const VoxelMap& map,
                const MatchOptions& o, int cols, Eigen::Matrix<double, 12, 12>& HtH,
                Eigen::Matrix<double, 12, 1>& Htr, double* sum_r2,
                Eigen::Matrix<double, 6, 6>* pose_info) const;
};

/// The IEKF update of (x, P) with the scan `pts` (LiDAR frame, undistorted
/// to the state's time) against `map`. Iterates relinearising (and
/// re-searching neighbours) until converged or max_iterations; the
/// covariance is updated once, at the last iterate. The Jacobian of
/// x_j [-] x_prior is taken as identity (as FAST-LIO2's code does for small
/// corrections). @note real-time safe.
UpdateSummary iekf_update(State& x, Covariance& P, const std::vector<Eigen::Vector3f>& pts,
                          const VoxelMap& map, const MatchOptions& o);

}  // namespace amflow::lio
