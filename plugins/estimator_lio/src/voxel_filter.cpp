#include "amflow/lio/voxel_filter.hpp"

#include <algorithm>

namespace amflow::lio {

VoxelFilter::VoxelFilter(double leaf, std::size_t max_points)
    : leaf_(leaf), inv_(static_cast<float>(1.0 / leaf)), index_(max_points) {
  sum_.reserve(max_points);
  count_.reserve(max_points);
  first_.reserve(max_points);
}

void VoxelFilter::filter(const std::vector<Eigen::Vector3f>& in, std::vector<Eigen::Vector3f>& out,
                         std::vector<std::int32_t>* source) {
  index_.clear();
  sum_.clear();
  count_.clear();
  first_.clear();
  const std::size_t n = std::min(in.size(), sum_.capacity());  // capacity bounds the table
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3f& p = in[i];
    if (!p.allFinite()) continue;
    const VoxelKey k = voxel_of(p, inv_);
    std::int32_t v = index_.find(k);
    if (v == VoxelIndex::kNone) {
      v = static_cast<std::int32_t>(sum_.size());
      index_.insert(k, v);
      sum_.push_back(Eigen::Vector3f::Zero());
      count_.push_back(0);
      first_.push_back(static_cast<std::int32_t>(i));
    }
    sum_[static_cast<std::size_t>(v)] += p;
    ++count_[static_cast<std::size_t>(v)];
  }
  out.clear();
  if (source) source->clear();
  for (std::size_t v = 0; v < sum_.size(); ++v) {
    out.push_back(sum_[v] / static_cast<float>(count_[v]));
    if (source) source->push_back(first_[v]);
  }
}

}  // namespace amflow::lio
