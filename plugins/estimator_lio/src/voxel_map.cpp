#include "amflow/lio/voxel_map.hpp"

#include <cmath>
#include <stdexcept>

namespace amflow::lio {

VoxelMap::VoxelMap(const VoxelMapOptions& o)
    : o_(o),
      inv_(static_cast<float>(1.0 / o.voxel_size)),
      min_d2_(static_cast<float>(o.min_point_distance * o.min_point_distance)),
      per_(static_cast<std::size_t>(std::max(o.max_points_per_voxel, 1))) {
  if (!(o.voxel_size > 0) || o.capacity == 0 || o.max_points_per_voxel < 1)
    throw std::invalid_argument(
        "VoxelMap: voxel_size, capacity and max_points_per_voxel must be > 0");
  index_.reset(o.capacity);
  slots_.resize(o.capacity);
  pts_.resize(o.capacity * per_);
}

std::size_t VoxelMap::bytes() const {
  return index_.bytes() + slots_.size() * sizeof(Slot) + pts_.size() * sizeof(Eigen::Vector3f);
}

void VoxelMap::clear() {
  index_.clear();
  head_ = tail_ = -1;
  used_ = 0;
  num_points_ = 0;
}

void VoxelMap::unlink(std::int32_t s) {
  Slot& e = slots_[static_cast<std::size_t>(s)];
  if (e.prev >= 0)
    slots_[static_cast<std::size_t>(e.prev)].next = e.next;
  else
    head_ = e.next;
  if (e.next >= 0)
    slots_[static_cast<std::size_t>(e.next)].prev = e.prev;
  else
    tail_ = e.prev;
  e.prev = e.next = -1;
}

void VoxelMap::push_front(std::int32_t s) {
  Slot& e = slots_[static_cast<std::size_t>(s)];
  e.prev = -1;
  e.next = head_;
  if (head_ >= 0) slots_[static_cast<std::size_t>(head_)].prev = s;
  head_ = s;
  if (tail_ < 0) tail_ = s;
}

void VoxelMap::touch(std::int32_t s) {
  if (s == head_) return;
  unlink(s);
  push_front(s);
}

std::int32_t VoxelMap::acquire(const VoxelKey& k) {
  std::int32_t s;
  if (static_cast<std::size_t>(used_) < slots_.size()) {
    s = used_++;
  } else {  // full: reuse the least recently updated voxel
    s = tail_;
    unlink(s);
    Slot& old = slots_[static_cast<std::size_t>(s)];
    index_.erase(old.key);
    num_points_ -= static_cast<std::size_t>(old.count);
    ++evictions_;
  }
  Slot& e = slots_[static_cast<std::size_t>(s)];
  e.key = k;
  e.count = 0;
  index_.insert(k, s);
  push_front(s);
  return s;
}

void VoxelMap::add(const std::vector<Eigen::Vector3f>& world_points) {
  for (const Eigen::Vector3f& p : world_points) {
    if (!p.allFinite()) continue;
    const VoxelKey k = voxel_of(p, inv_);
    std::int32_t s = index_.find(k);
    if (s == VoxelIndex::kNone)
      s = acquire(k);
    else
      touch(s);
    Slot& e = slots_[static_cast<std::size_t>(s)];
    if (static_cast<std::size_t>(e.count) >= per_) continue;
    Eigen::Vector3f* v = &pts_[static_cast<std::size_t>(s) * per_];
    bool duplicate = false;
    for (int i = 0; i < e.count && !duplicate; ++i) duplicate = (v[i] - p).squaredNorm() < min_d2_;
    if (duplicate) continue;
    v[e.count++] = p;
    ++num_points_;
  }
}

void VoxelMap::collect(std::vector<Eigen::Vector3f>& out) const {
  out.reserve(out.size() + num_points_);
  for (std::int32_t s = head_; s >= 0; s = slots_[static_cast<std::size_t>(s)].next) {
    const Eigen::Vector3f* v = &pts_[static_cast<std::size_t>(s) * per_];
    out.insert(out.end(), v, v + slots_[static_cast<std::size_t>(s)].count);
  }
}

void VoxelMap::nearest(const Eigen::Vector3f& q, int k, float max_distance, Neighbours& out) const {
  out.count = 0;
  k = std::clamp(k, 1, kMaxNeighbours);
  float worst = max_distance * max_distance;
  // The 2x2x2 block of voxels whose shared corner is nearest q.
  const Eigen::Vector3f g = q * inv_;
  const VoxelKey c = voxel_of(q, inv_);
  const int dx = (g.x() - static_cast<float>(c.x)) < 0.5f ? -1 : 1;
  const int dy = (g.y() - static_cast<float>(c.y)) < 0.5f ? -1 : 1;
  const int dz = (g.z() - static_cast<float>(c.z)) < 0.5f ? -1 : 1;
  for (int i = 0; i < 8; ++i) {
    const VoxelKey key{c.x + ((i & 1) ? dx : 0), c.y + ((i & 2) ? dy : 0),
                       c.z + ((i & 4) ? dz : 0)};
    const std::int32_t s = index_.find(key);
    if (s == VoxelIndex::kNone) continue;
    const Slot& e = slots_[static_cast<std::size_t>(s)];
    const Eigen::Vector3f* v = &pts_[static_cast<std::size_t>(s) * per_];
    for (int j = 0; j < e.count; ++j) {
      const float d2 = (v[j] - q).squaredNorm();
      if (d2 >= worst && out.count == k) continue;
      if (d2 >= max_distance * max_distance) continue;
      // Insertion into the sorted list of the best k.
      int pos = std::min(out.count, k - 1);
      if (out.count < k) ++out.count;
      while (pos > 0 && out.sq_dist[static_cast<std::size_t>(pos - 1)] > d2) {
        out.sq_dist[static_cast<std::size_t>(pos)] = out.sq_dist[static_cast<std::size_t>(pos - 1)];
        out.points[static_cast<std::size_t>(pos)] = out.points[static_cast<std::size_t>(pos - 1)];
        --pos;
      }
      out.sq_dist[static_cast<std::size_t>(pos)] = d2;
      out.points[static_cast<std::size_t>(pos)] = v[j];
      if (out.count == k) worst = out.sq_dist[static_cast<std::size_t>(k - 1)];
    }
  }
}

}  // namespace amflow::lio
