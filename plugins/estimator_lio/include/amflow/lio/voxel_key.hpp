#pragma once
/// @file
/// Integer voxel coordinates and a fixed-capacity open-addressing hash table
/// from them (linear probing, backward-shift deletion): no allocation after
/// construction, which the hot path needs.

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <vector>

namespace amflow::lio {

struct VoxelKey {
  std::int32_t x = 0, y = 0, z = 0;
  bool operator==(const VoxelKey&) const = default;
};

inline VoxelKey voxel_of(const Eigen::Vector3f& p, float inv_size) {
  return {static_cast<std::int32_t>(std::floor(p.x() * inv_size)),
          static_cast<std::int32_t>(std::floor(p.y() * inv_size)),
          static_cast<std::int32_t>(std::floor(p.z() * inv_size))};
}

/// The spatial hash of Teschner et al. (large primes, xor), as iVox uses.
inline std::uint64_t hash_key(const VoxelKey& k) {
  const auto h = (static_cast<std::uint64_t>(static_cast<std::uint32_t>(k.x)) * 73856093u) ^
                 (static_cast<std::uint64_t>(static_cast<std::uint32_t>(k.y)) * 19349669u) ^
                 (static_cast<std::uint64_t>(static_cast<std::uint32_t>(k.z)) * 83492791u);
  return h * 0x9E3779B97F4A7C15ull;  // spread the low bits over the table
}

/// VoxelKey -> std::int32_t, at most `capacity` entries (the table has at
/// least twice as many slots, a power of two).
class VoxelIndex {
 public:
  static constexpr std::int32_t kNone = -1;
  explicit VoxelIndex(std::size_t capacity = 0) { reset(capacity); }

  void reset(std::size_t capacity) {
    std::size_t n = 16;
    while (n < 2 * capacity) n *= 2;
    keys_.assign(n, VoxelKey{});
    values_.assign(n, kNone);
    mask_ = n - 1;
    size_ = 0;
  }
  std::size_t size() const { return size_; }
  std::size_t slots() const { return keys_.size(); }

  std::int32_t find(const VoxelKey& k) const {
    for (std::size_t i = hash_key(k) & mask_;; i = (i + 1) & mask_) {
      if (values_[i] == kNone) return kNone;
      if (keys_[i] == k) return values_[i];
    }
  }
  /// Inserts k -> v (k must be absent and size() below the capacity).
  void insert(const VoxelKey& k, std::int32_t v) {
    std::size_t i = hash_key(k) & mask_;
    while (values_[i] != kNone) i = (i + 1) & mask_;
    keys_[i] = k;
    values_[i] = v;
    ++size_;
  }
  /// Removes k if present (backward-shift: no tombstones, probes stay short).
  void erase(const VoxelKey& k) {
    std::size_t i = hash_key(k) & mask_;
    for (;; i = (i + 1) & mask_) {
      if (values_[i] == kNone) return;
      if (keys_[i] == k) break;
    }
    values_[i] = kNone;
    --size_;
    for (std::size_t j = (i + 1) & mask_; values_[j] != kNone; j = (j + 1) & mask_) {
      const std::size_t home = hash_key(keys_[j]) & mask_;
      // Move j back into the hole at i if its home is not in (i, j].
      const bool between = (i <= j) ? (home > i && home <= j) : (home > i || home <= j);
      if (!between) {
        keys_[i] = keys_[j];
        values_[i] = values_[j];
        values_[j] = kNone;
        i = j;
      }
    }
  }
  void clear() {
    std::fill(values_.begin(), values_.end(), kNone);
    size_ = 0;
  }
  std::size_t bytes() const { return keys_.size() * (sizeof(VoxelKey) + sizeof(std::int32_t)); }

 private:
  std::vector<VoxelKey> keys_;
  std::vector<std::int32_t> values_;
  std::size_t mask_ = 15, size_ = 0;
};

}  // namespace amflow::lio
