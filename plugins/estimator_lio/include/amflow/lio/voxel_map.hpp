#pragma once
/// @file
/// The incremental local map: points in hashed voxels (after iVox, Bai et
/// al. 2022), at most `max_points_per_voxel` per voxel, at most
/// `capacity` voxels. When full, the least recently updated voxel is
/// evicted (LRU): memory is fixed at construction, whatever the flight.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

#include "amflow/lio/voxel_key.hpp"

namespace amflow::lio {

struct VoxelMapOptions {
  double voxel_size = 0.5;        ///< m
  int max_points_per_voxel = 10;  ///< points kept per voxel
  /// A point closer than this to one already in its voxel is not added, m.
  double min_point_distance = 0.1;
  std::size_t capacity = 100000;  ///< voxels
};

/// The k nearest map points of a query (k <= kMaxNeighbours), nearest first.
inline constexpr int kMaxNeighbours = 8;
struct Neighbours {
  int count = 0;
  std::array<Eigen::Vector3f, kMaxNeighbours> points;
  std::array<float, kMaxNeighbours> sq_dist;
};

class VoxelMap {
 public:
  /// @throws std::invalid_argument for a non-positive size or capacity.
  explicit VoxelMap(const VoxelMapOptions& o = {});

  /// Adds world points (each to its voxel, if it has room and the point is
  /// not a near-duplicate); refreshes the voxels it touches, evicting the
  /// least recently updated ones when full. @note real-time safe.
  void add(const std::vector<Eigen::Vector3f>& world_points);
  /// The k nearest points within `max_distance` of q among the 8 voxels of
  /// the 2x2x2 block nearest q (exact for distances up to voxel_size / 2).
  /// @note real-time safe.
  void nearest(const Eigen::Vector3f& q, int k, float max_distance, Neighbours& out) const;

  /// Appends every point of the map to `out`, voxel by voxel (most recently
  /// updated first). Allocates: not for the real-time path.
  void collect(std::vector<Eigen::Vector3f>& out) const;

  std::size_t voxels() const { return index_.size(); }
  std::size_t points() const { return num_points_; }
  std::size_t evictions() const { return evictions_; }
  /// Bytes held (fixed at construction: the voxel pool and its index).
  std::size_t bytes() const;
  bool contains(const Eigen::Vector3f& p) const {
    return index_.find(voxel_of(p, inv_)) != VoxelIndex::kNone;
  }
  const VoxelMapOptions& options() const { return o_; }
  void clear();

 private:
  std::int32_t acquire(const VoxelKey& k);  // a slot for a new voxel (may evict)
  void touch(std::int32_t s);               // move to the front of the LRU list
  void unlink(std::int32_t s);
  void push_front(std::int32_t s);

  struct Slot {
    VoxelKey key;
    std::int32_t prev = -1, next = -1;
    std::int32_t count = 0;
  };
  VoxelMapOptions o_;
  float inv_, min_d2_;
  std::size_t per_;
  VoxelIndex index_;
  std::vector<Slot> slots_;
  std::vector<Eigen::Vector3f> pts_;  // slot s owns pts_[s * per_ .. + count)
  std::int32_t head_ = -1, tail_ = -1, used_ = 0;
  std::size_t num_points_ = 0, evictions_ = 0;
};

}  // namespace amflow::lio
