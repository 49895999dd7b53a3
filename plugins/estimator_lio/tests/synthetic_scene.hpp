#pragma once
// Test scenes with exact geometry: an axis-aligned room (with a pillar, so
// no direction is a symmetry of it) or a lone floor, ray-cast analytically.
#include <Eigen/Core>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace amflow::lio::test {

struct Box {
  Eigen::Vector3d lo, hi;
  /// Distance along unit d from o to the box surface (o inside: exit; outside: entry), or inf.
  double ray(const Eigen::Vector3d& o, const Eigen::Vector3d& d, bool inside) const {
    double tmin = -std::numeric_limits<double>::infinity(),
           tmax = std::numeric_limits<double>::infinity();
    for (int i = 0; i < 3; ++i) {
      if (std::abs(d(i)) < 1e-12) {
        if (o(i) < lo(i) || o(i) > hi(i)) return std::numeric_limits<double>::infinity();
        continue;
      }
      double a = (lo(i) - o(i)) / d(i), b = (hi(i) - o(i)) / d(i);
      if (a > b) std::swap(a, b);
      tmin = std::max(tmin, a);
      tmax = std::min(tmax, b);
    }
    if (tmax < tmin) return std::numeric_limits<double>::infinity();
    const double t = inside ? tmax : tmin;
    return t > 1e-9 ? t : std::numeric_limits<double>::infinity();
  }
};

struct Scene {
  bool floor_only = false;
  Box room{{-10, -8, 0}, {12, 9, 6}};
  Box pillar{{2, 1.5, 0}, {3, 3.5, 6}};
  Box crate{{-4, -5, 0}, {-2.5, -3.8, 1.2}};

  double ray(const Eigen::Vector3d& o, const Eigen::Vector3d& d) const {
    if (floor_only) return d.z() < -1e-9 ? -o.z() / d.z() : std::numeric_limits<double>::infinity();
    return std::min({room.ray(o, d, true), pillar.ray(o, d, false), crate.ray(o, d, false)});
  }
  /// Points on every surface, by casting a dense sphere of rays from a few places.
  std::vector<Eigen::Vector3f> sample(int rays_per_origin, std::uint32_t seed) const {
    std::mt19937 rng(seed);
    std::normal_distribution<double> n(0, 1);
    std::vector<Eigen::Vector3f> out;
    const Eigen::Vector3d origins[] = {{0, 0, 1.5}, {6, -4, 3}, {-6, 5, 2}, {8, 6, 4}, {-7, -6, 1}};
    for (const auto& o : origins)
      for (int i = 0; i < rays_per_origin; ++i) {
        const Eigen::Vector3d d = Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
        const double t = ray(o, d);
        if (t < 40) out.push_back((o + t * d).cast<float>());
      }
    return out;
  }
};

}  // namespace amflow::lio::test
