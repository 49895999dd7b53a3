#pragma once
/// @file
/// Scan-to-map registration without an IMU: the filter's own IEKF update
/// (same residuals, same plane fit, same map) from a pose prior. Used to
/// check the matching code on real scans, and for relocalisation.

#include <Eigen/Geometry>
#include <vector>

#include "amflow/lio/scan_matcher.hpp"
#include "amflow/lio/voxel_map.hpp"

namespace amflow::lio {

struct RegistrationResult {
  Eigen::Isometry3d map_T_scan = Eigen::Isometry3d::Identity();
  UpdateSummary summary;
};

/// Registers `scan` (its own frame) to `map` starting from `initial`. The
/// prior is a zero-mean Gaussian on the pose with the given standard
/// deviations (broad: the scan decides). `o.max_iterations` bounds the
/// relinearisations. @note real-time safe.
RegistrationResult register_scan(const VoxelMap& map, const std::vector<Eigen::Vector3f>& scan,
                                 const Eigen::Isometry3d& initial, const MatchOptions& o,
                                 double prior_position_std = 1.0, double prior_rotation_std = 0.5);

}  // namespace amflow::lio
