#include "amflow/sim/lidar.hpp"

#include <cmath>

#include "amflow/sim/scene.hpp"

namespace amflow::sim {
namespace {
double frac(double x) { return x - std::floor(x); }
}  // namespace

Lidar::Lidar(const mjModel* m, int site, const LidarParams& p, std::uint64_t seed)
    : m_(m), site_(site), p_(p), rng_(seed),
      period_ns_(static_cast<std::int64_t>(std::llround(1e9 / p.rate))) {
  for (int g = 0; g < mjNGROUP; ++g) groups_[g] = (g == kVehicleGeomGroup) ? 0 : 1;
  building_.points.reserve(static_cast<std::size_t>(p_.points_per_scan));
  done_.points.reserve(static_cast<std::size_t>(p_.points_per_scan));
}

Eigen::Vector3d Lidar::direction(std::int64_t s, int k, std::uint8_t* line) const {
  const std::int64_t g = s * p_.points_per_scan + k;
  const int l = static_cast<int>(g % p_.lines);
  if (line) *line = static_cast<std::uint8_t>(l);
  // Azimuth: the head turns revolutions_per_scan times per scan; the lines
  // are spread around it. Elevation: a triangle wave at a frequency
  // incommensurate with the azimuth (golden ratio), phase-shifted per line.
  const double n = static_cast<double>(p_.points_per_scan);
  const double az = 2.0 * M_PI * (frac(static_cast<double>(g) * p_.revolutions_per_scan / n) +
                                  static_cast<double>(l) / p_.lines);
  const double u = frac(static_cast<double>(g) * 0.6180339887498949 / 97.0 +
                        static_cast<double>(l) / p_.lines);
  const double tri = 1.0 - std::abs(2.0 * u - 1.0);
  const double el = p_.elevation_min + (p_.elevation_max - p_.elevation_min) * tri;
  return {std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el)};
}

void Lidar::cast(const mjData* d, std::int64_t s, int k, msgs::PointCloud& out) {
  std::uint8_t line = 0;
  const Eigen::Vector3d dir = direction(s, k, &line);
  const mjtNum* R = d->site_xmat + 9 * site_;  // row-major world_R_site
  const mjtNum* o = d->site_xpos + 3 * site_;
  mjtNum vec[3];
  for (int r = 0; r < 3; ++r) vec[r] = R[3 * r] * dir.x() + R[3 * r + 1] * dir.y() + R[3 * r + 2] * dir.z();
  int geom = -1;
  const mjtNum dist = mj_ray(m_, d, o, vec, groups_, 1, -1, &geom);
  // Always draw the same numbers per ray so that the streams stay aligned.
  const double noise = rng_.normal(0.0, p_.range_std);
  const double drop = rng_.uniform();
  if (dist < 0 || dist > p_.range_max || dist < p_.range_min || drop < p_.dropout) return;
  const double r = std::max(dist + noise, 0.0);
  msgs::Point pt;
  pt.x = static_cast<float>(dir.x() * r);
  pt.y = static_cast<float>(dir.y() * r);
  pt.z = static_cast<float>(dir.z() * r);
  // Reflectivity from the material's brightness (Livox: 0..255).
  double bright = 0.5;
  if (geom >= 0) {
    const int mat = m_->geom_matid[geom];
    const float* c = mat >= 0 ? m_->mat_rgba + 4 * mat : m_->geom_rgba + 4 * geom;
    bright = (c[0] + c[1] + c[2]) / 3.0;
  }
  pt.intensity = static_cast<float>(255.0 * bright);
  pt.time_offset = static_cast<float>(static_cast<double>(k) / (p_.rate * p_.points_per_scan));
  pt.line = line;
  out.points.push_back(pt);
}

bool Lidar::advance(const mjData* d, Time t, double dt) {
  const std::int64_t n = p_.points_per_scan;
  const std::int64_t end_ns = t.ns + static_cast<std::int64_t>(std::llround(dt * 1e9));
  bool completed = false;
  for (;;) {
    const std::int64_t s = next_ / n;
    const int k = static_cast<int>(next_ % n);
    const std::int64_t t_pt = s * period_ns_ + k * period_ns_ / n;
    if (t_pt >= end_ns) break;
    if (k == 0) {
      building_.points.clear();
      building_.stamp = Time{t_pt};
    }
    cast(d, s, k, building_);
    ++next_;
    if (k == n - 1) {
      building_.duration = static_cast<double>(n - 1) / (p_.rate * static_cast<double>(n));
      std::swap(building_, done_);
      completed = true;
    }
  }
  return completed;
}

void Lidar::scan_now(const mjData* d, Time t, msgs::PointCloud& out) {
  out.points.clear();
  out.stamp = t;
  const std::int64_t s = next_ / p_.points_per_scan;
  for (int k = 0; k < p_.points_per_scan; ++k) cast(d, s, k, out);
  out.duration = (p_.points_per_scan - 1) / (p_.rate * p_.points_per_scan);
}

}  // namespace amflow::sim
