#pragma once
/// @file
/// Voxel-grid downsampling by a hashed grid: one point per occupied voxel of
/// edge `leaf`, the centroid of the points that fell in it.

#include <Eigen/Core>
#include <vector>

#include "amflow/lio/voxel_key.hpp"

namespace amflow::lio {

class VoxelFilter {
 public:
  /// `max_points`: the most input points per call (sizes the table once).
  VoxelFilter(double leaf, std::size_t max_points);
  /// Downsamples `in` into `out` (cleared first), keeping for each output
  /// point the index of one input point in `source` (the first in its voxel;
  /// may be null). @note real-time safe once `out` has capacity.
  void filter(const std::vector<Eigen::Vector3f>& in, std::vector<Eigen::Vector3f>& out,
              std::vector<std::int32_t>* source = nullptr);
  double leaf() const { return leaf_; }

 private:
  double leaf_;
  float inv_;
  VoxelIndex index_;
  std::vector<Eigen::Vector3f> sum_;
  std::vector<int> count_;
  std::vector<std::int32_t> first_;
};

}  // namespace amflow::lio
