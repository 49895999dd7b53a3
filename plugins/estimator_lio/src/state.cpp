#include "amflow/lio/state.hpp"

#include <cmath>

#include "amflow/math/rotation.hpp"

namespace amflow::lio {

using math::skew;
using math::so3_exp;
using math::so3_log;

Eigen::Matrix<double, 3, 2> s2_basis(const Eigen::Vector3d& g) {
  const Eigen::Vector3d u = g.normalized();
  // The world axis least aligned with g seeds the basis; the choice only
  // switches far from the usual g ~ -z, and never for a fixed g.
  Eigen::Index k = 0;
  u.cwiseAbs().minCoeff(&k);
  const Eigen::Vector3d a = u.cross(Eigen::Vector3d::Unit(k)).normalized();
  const Eigen::Vector3d b = u.cross(a);
  Eigen::Matrix<double, 3, 2> B;
  B << a, b;
  return B;
}

Eigen::Vector3d s2_plus(const Eigen::Vector3d& g, const Eigen::Vector2d& d) {
  return so3_exp(s2_basis(g) * d) * g;
}

Eigen::Vector2d s2_minus(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const Eigen::Vector3d c = b.cross(a);
  const double s = c.norm(), co = b.dot(a);
  if (s < 1e-15) return Eigen::Vector2d::Zero();  // equal (antipodal is out of reach)
  const Eigen::Vector3d w = std::atan2(s, co) / s * c;
  return s2_basis(b).transpose() * w;
}

Eigen::Matrix<double, 3, 2> s2_plus_jacobian(const Eigen::Vector3d& g) {
  return -skew(g) * s2_basis(g);
}

State State::plus(const ErrorVector& d) const {
  State x;
  x.R = R * so3_exp(d.segment<3>(idx::kRot));
  x.p = p + d.segment<3>(idx::kPos);
  x.R_IL = R_IL * so3_exp(d.segment<3>(idx::kExtRot));
  x.t_IL = t_IL + d.segment<3>(idx::kExtPos);
  x.v = v + d.segment<3>(idx::kVel);
  x.bg = bg + d.segment<3>(idx::kBg);
  x.ba = ba + d.segment<3>(idx::kBa);
  x.g = s2_plus(g, d.segment<2>(idx::kGrav));
  return x;
}

ErrorVector State::minus(const State& y) const {
  ErrorVector d;
  d.segment<3>(idx::kRot) = so3_log(y.R.transpose() * R);
  d.segment<3>(idx::kPos) = p - y.p;
  d.segment<3>(idx::kExtRot) = so3_log(y.R_IL.transpose() * R_IL);
  d.segment<3>(idx::kExtPos) = t_IL - y.t_IL;
  d.segment<3>(idx::kVel) = v - y.v;
  d.segment<3>(idx::kBg) = bg - y.bg;
  d.segment<3>(idx::kBa) = ba - y.ba;
  d.segment<2>(idx::kGrav) = s2_minus(g, y.g);
  return d;
}

bool State::finite() const {
  return R.allFinite() && p.allFinite() && R_IL.allFinite() && t_IL.allFinite() && v.allFinite() &&
         bg.allFinite() && ba.allFinite() && g.allFinite();
}

}  // namespace amflow::lio
