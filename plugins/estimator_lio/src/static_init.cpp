#include "amflow/lio/static_init.hpp"

#include <cmath>

namespace amflow::lio {

StaticInitializer::StaticInitializer(const StaticInitOptions& o) : o_(o) {
  win_.reserve(static_cast<std::size_t>(std::max(o.samples, 1)));
}

bool StaticInitializer::add(const ImuSample& s) {
  if (done_) return false;
  win_.push_back(s);
  if (static_cast<int>(win_.size()) < std::max(o_.samples, 1)) return false;
  Eigen::Vector3d mg = Eigen::Vector3d::Zero(), ma = Eigen::Vector3d::Zero();
  for (const auto& w : win_) {
    mg += w.gyro;
    ma += w.accel;
  }
  const double n = static_cast<double>(win_.size());
  mg /= n;
  ma /= n;
  Eigen::Vector3d vg = Eigen::Vector3d::Zero(), va = Eigen::Vector3d::Zero();
  for (const auto& w : win_) {
    vg += (w.gyro - mg).cwiseAbs2();
    va += (w.accel - ma).cwiseAbs2();
  }
  const double sg = std::sqrt(vg.maxCoeff() / n), sa = std::sqrt(va.maxCoeff() / n);
  if (sg > o_.max_gyro_std || sa > o_.max_accel_std || ma.norm() < 1.0) {
    win_.clear();  // moving (or no gravity seen): start a new window
    ++restarts_;
    return false;
  }
  // At rest the specific force is R^T (0, 0, |g|): roll and pitch of ZYX.
  res_.roll = std::atan2(ma.y(), ma.z());
  res_.pitch = std::atan2(-ma.x(), std::hypot(ma.y(), ma.z()));
  res_.gyro_bias = mg;
  res_.mean_accel = ma;
  res_.t = s.t;
  done_ = true;
  return true;
}

}  // namespace amflow::lio
