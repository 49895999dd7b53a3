#include "amflow/sim/mocap.hpp"

#include <cmath>

#include "amflow/math/rotation.hpp"

namespace amflow::sim {

void MocapModel::capture(Time t, const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
  msgs::Pose m;
  m.stamp = t;
  for (int i = 0; i < 3; ++i) m.position(i) = p(i) + rng_.normal(0.0, p_.position_std);
  Eigen::Vector3d dw;
  for (int i = 0; i < 3; ++i) dw(i) = rng_.normal(0.0, p_.orientation_std);
  // Small rotation error on the world side.
  m.orientation = Eigen::Quaterniond(math::so3_exp(dw)) * q;
  m.orientation.normalize();
  pending_.push_back(m);
}

std::optional<msgs::Pose> MocapModel::deliver(Time now) {
  if (pending_.empty()) return std::nullopt;
  if (pending_.front().stamp + Time::from_seconds(p_.latency) > now) return std::nullopt;
  msgs::Pose m = pending_.front();
  pending_.pop_front();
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
