#include "amflow/sim/wind.hpp"

#include <algorithm>
#include <cmath>

namespace amflow::sim {

Wind::Wind(const WindParams& p, std::uint64_t seed) : p_(p), rng_(seed) {
  // MIL-F-8785C low altitude, h in feet (clamped to its validity at 10 ft).
  const double h_ft = std::max(p.altitude / 0.3048, 10.0);
  const double den = 0.177 + 0.000823 * h_ft;
  const double l_uv = h_ft / std::pow(den, 1.2) * 0.3048;  // m
  const double l_w = h_ft * 0.3048;
  const double s_w = 0.1 * p.w20;
  const double s_uv = s_w / std::pow(den, 0.4);
  sigma_ = {s_uv, s_uv, s_w};
  length_ = {l_uv, l_uv, l_w};
  // Start in the stationary distribution, so no warm-up transient.
  for (int i = 0; i < 3; ++i) gust_(i) = rng_.normal(0.0, sigma_(i));
}

void Wind::step(double dt) {
  if (!p_.enabled) return;
  // Taylor's frozen turbulence: the gust field passes at the mean speed.
  const double v = std::max(p_.steady.norm(), 0.5);
  for (int i = 0; i < 3; ++i) {
    const double phi = std::exp(-v * dt / length_(i));
    gust_(i) = phi * gust_(i) + sigma_(i) * std::sqrt(1.0 - phi * phi) * rng_.normal();
  }
}

Eigen::Vector3d Wind::velocity() const {
  if (!p_.enabled) return Eigen::Vector3d::Zero();
  // Gust components u along the mean wind, v across it, w vertical.
  Eigen::Vector3d u = p_.steady;
  u.z() = 0.0;
  if (u.norm() < 1e-6) u = Eigen::Vector3d::UnitX();
  u.normalize();
  const Eigen::Vector3d w = Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d vdir = w.cross(u);
  return p_.steady + gust_(0) * u + gust_(1) * vdir + gust_(2) * w;
}

Eigen::Vector3d Wind::drag_force(const Eigen::Vector3d& v_body) const {
  // Still air (wind disabled) still drags a moving vehicle.
  const Eigen::Vector3d rel = velocity() - v_body;
  return 0.5 * p_.air_density * p_.drag_coefficient * p_.area * rel.norm() * rel;
}

}  // namespace amflow::sim
