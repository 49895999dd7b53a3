#include "amflow/sim/mocap.hpp"

#include <cmath>

#include "amflow/math/rotation.hpp"

namespace amflow::sim {

MocapModel::MocapModel(const MocapParams& p, std::uint64_t seed)
    : p_(p), rng_(seed), ring_(static_cast<std::size_t>(std::ceil(p.latency * p.rate)) + 4) {}

void MocapModel::capture(Time t, const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
  msgs::Pose m;
  m.stamp = t;
  for (int i = 0; i < 3; ++i) m.position(i) = p(i) + rng_.normal(0.0, p_.position_std);
  Eigen::Vector3d dw;
  for (int i = 0; i < 3; ++i) dw(i) = rng_.normal(0.0, p_.orientation_std);
  // Small rotation error on the world side.
  m.orientation = Eigen::Quaterniond(math::so3_exp(dw)) * q;
  m.orientation.normalize();
  if (count_ == ring_.size()) {
    head_ = (head_ + 1) % ring_.size();
    --count_;
  }
  ring_[(head_ + count_) % ring_.size()] = m;
  ++count_;
}

std::optional<msgs::Pose> MocapModel::deliver(Time now) {
  if (count_ == 0) return std::nullopt;
  const msgs::Pose& m = ring_[head_];
  if (m.stamp + Time::from_seconds(p_.latency) > now) return std::nullopt;
  head_ = (head_ + 1) % ring_.size();
  --count_;
  return m;
}

double EncoderModel::resolution() const { return 2.0 * M_PI / p_.counts_per_rev; }

void EncoderModel::sample(Time t, const double* q, const double* qd, int n, msgs::JointState& out) {
  out.stamp = t;
  out.position.resize(static_cast<std::size_t>(n));
  out.velocity.resize(static_cast<std::size_t>(n));
  const double res = resolution();
  for (int i = 0; i < n; ++i) {
    const double noisy = q[i] + (p_.position_std > 0 ? rng_.normal(0.0, p_.position_std) : 0.0);
    out.position[static_cast<std::size_t>(i)] = std::round(noisy / res) * res;
    out.velocity[static_cast<std::size_t>(i)] = qd[i] + rng_.normal(0.0, p_.velocity_std);
  }
}

}  // namespace amflow::sim
