#include "amflow/lio/state.hpp"

#include <cmath>

#include "amflow/math/rotation.hpp"

namespace amflow::lio {

using math::skew;
using math::so3_exp;
using math::so3_log;

Eigen::Matrix<double, 3, 2> s2_basis(const Eigen::Vector3d& g) {
  const Eigen::Vector3d u = g.normalized();
  Eigen::Matrix<double, 3, 2> B;
  // On the lower hemisphere, where gravity lives: the world's x and y axes
  // carried by the smallest rotation that takes -z to u. The basis is then a
  // smooth function of g around -z, so the filter's covariance, written in
  // this basis, keeps its meaning when an update moves g a little. (A basis
  // seeded by "the world axis least aligned with g" switches by 90 degrees
  // whenever |g_x| and |g_y| swap order, which they do near -z all the time,
  // silently rotating the gravity rows of the covariance.)
  const double c = -u.z();  // cos of the angle between -z and u
  if (c > -0.5) {
    // R = I + [v]x + [v]x^2 / (1 + c), v = (-z) x u = (u_y, -u_x, 0).
    const Eigen::Vector3d v(u.y(), -u.x(), 0.0);
    const Eigen::Matrix3d V = skew(v);
    const Eigen::Matrix3d R = Eigen::Matrix3d::Identity() + V + V * V / (1.0 + c);
    B << R.col(0), R.col(1);
    return B;
  }
  // Upper hemisphere (never gravity): the world axis least aligned with u.
  Eigen::Index k = 0;
  u.cwiseAbs().minCoeff(&k);
  const Eigen::Vector3d a = u.cross(Eigen::Vector3d::Unit(k)).normalized();
  B << a, u.cross(a);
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
