#include "amflow/sim/lidar.hpp"

#include <algorithm>
#include <cmath>

#include "amflow/sim/scene.hpp"

namespace amflow::sim {
namespace {
double frac(double x) { return x - std::floor(x); }
}  // namespace

Lidar::Lidar(const mjModel* m, int site, const LidarParams& p, std::uint64_t seed)
    : m_(m),
      site_(site),
      p_(p),
      rng_(seed),
      period_ns_(static_cast<std::int64_t>(std::llround(1e9 / p.rate))) {
  for (int g = 0; g < mjNGROUP; ++g) groups_[g] = (g == kVehicleGeomGroup) ? 0 : 1;
  // The geoms mj_ray would test: in a visible group and not transparent.
  for (int g = 0; g < m->ngeom; ++g) {
    const int grp = m->geom_group[g];
    if (grp >= 0 && grp < mjNGROUP && !groups_[grp]) continue;
    const int mat = m->geom_matid[g];
    const float alpha = mat >= 0 ? m->mat_rgba[4 * mat + 3] : m->geom_rgba[4 * g + 3];
    if (alpha == 0.0f) continue;
    candidates_.push_back(g);
  }
  bins_.resize(kBins);
  for (auto& b : bins_) b.reserve(candidates_.size());
  always_.reserve(candidates_.size());
  building_.points.reserve(static_cast<std::size_t>(p_.points_per_scan));
  done_.points.reserve(static_cast<std::size_t>(p_.points_per_scan));
}

Eigen::Vector3d Lidar::direction(std::int64_t s, int k, std::uint8_t* line, double* azimuth) const {
  const std::int64_t g = s * p_.points_per_scan + k;
  const int l = static_cast<int>(g % p_.lines);
  if (line) *line = static_cast<std::uint8_t>(l);
  // Azimuth: the head turns revolutions_per_scan times per scan; the lines
  // are spread around it. Elevation: a triangle wave at a frequency
  // incommensurate with the azimuth (golden ratio), phase-shifted per line.
  const double n = static_cast<double>(p_.points_per_scan);
  const double az = 2.0 * M_PI *
                    (frac(static_cast<double>(g) * p_.revolutions_per_scan / n) +
                     static_cast<double>(l) / p_.lines);
  const double u =
      frac(static_cast<double>(g) * 0.6180339887498949 / 97.0 + static_cast<double>(l) / p_.lines);
  const double tri = 1.0 - std::abs(2.0 * u - 1.0);
  if (azimuth) *azimuth = 2.0 * M_PI * frac(az / (2.0 * M_PI));
  const double el = p_.elevation_min + (p_.elevation_max - p_.elevation_min) * tri;
  return {std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el)};
}

void Lidar::cast(const mjData* d, std::int64_t s, int k, msgs::PointCloud& out) {
  std::uint8_t line = 0;
  double az = 0.0;
  const Eigen::Vector3d dir = direction(s, k, &line, &az);
  const mjtNum* R = d->site_xmat + 9 * site_;  // row-major world_R_site
  const mjtNum* o = d->site_xpos + 3 * site_;
  mjtNum vec[3];
  for (int r = 0; r < 3; ++r)
    vec[r] = R[3 * r] * dir.x() + R[3 * r + 1] * dir.y() + R[3 * r + 2] * dir.z();
  int geom = -1;
  const mjtNum dist = ray(d, o, vec, az, &geom);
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

void Lidar::prepare(const mjData* d) {
  // Each geom's bounding sphere covers an azimuth interval as seen from the
  // sensor (its disc projected on the sensor's xy plane): a ray only tests
  // the geoms of its azimuth bin. Planes and spheres around the sensor's
  // vertical axis go in every bin.
  for (auto& b : bins_) b.clear();
  always_.clear();
  const mjtNum* R = d->site_xmat + 9 * site_;
  const mjtNum* o = d->site_xpos + 3 * site_;
  const double bin_w = 2.0 * M_PI / kBins;
  for (int g : candidates_) {
    const double rb = m_->geom_rbound[g];
    if (m_->geom_type[g] == mjGEOM_PLANE || rb <= 0) {
      always_.push_back(g);
      continue;
    }
    const mjtNum* c = d->geom_xpos + 3 * g;
    const double wx = c[0] - o[0], wy = c[1] - o[1], wz = c[2] - o[2];
    const double vx = R[0] * wx + R[3] * wy + R[6] * wz;  // R^T (c - o)
    const double vy = R[1] * wx + R[4] * wy + R[7] * wz;
    const double rho = std::hypot(vx, vy);
    if (rho <= rb * 1.001 + 1e-6) {
      always_.push_back(g);
      continue;
    }
    const double half = std::asin(std::min(1.0, rb / rho));
    double center = std::atan2(vy, vx);
    if (center < 0) center += 2.0 * M_PI;
    // One bin of margin each side for rounding.
    const int lo = static_cast<int>(std::floor((center - half) / bin_w)) - 1;
    const int hi = static_cast<int>(std::floor((center + half) / bin_w)) + 1;
    for (int b = lo; b <= hi && b - lo < kBins; ++b)
      bins_[static_cast<std::size_t>(((b % kBins) + kBins) % kBins)].push_back(g);
  }
}

double Lidar::ray(const mjData* d, const mjtNum origin[3], const mjtNum vec[3], double azimuth,
                  int* geom) const {
  int bin = static_cast<int>(azimuth * kBins / (2.0 * M_PI));
  bin = std::clamp(bin, 0, kBins - 1);
  double best = -1;
  int best_g = -1;
  auto test = [&](int g) {
    double x;
    const int type = m_->geom_type[g];
    if (type == mjGEOM_MESH)
      x = mj_rayMesh(m_, d, g, origin, vec);
    else if (type == mjGEOM_HFIELD)
      x = mj_rayHfield(m_, d, g, origin, vec);
    else
      x = mju_rayGeom(d->geom_xpos + 3 * g, d->geom_xmat + 9 * g, m_->geom_size + 3 * g, origin,
                      vec, type);
    if (x >= 0 && (best < 0 || x < best)) {
      best = x;
      best_g = g;
    }
  };
  for (int g : always_) test(g);
  for (int g : bins_[static_cast<std::size_t>(bin)]) test(g);
  if (geom) *geom = best_g;
  return best;
}

bool Lidar::advance(const mjData* d, Time t, double dt) {
  const std::int64_t n = p_.points_per_scan;
  const std::int64_t end_ns = t.ns + static_cast<std::int64_t>(std::llround(dt * 1e9));
  bool completed = false;
  prepare(d);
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
  prepare(d);
  for (int k = 0; k < p_.points_per_scan; ++k) cast(d, s, k, out);
  out.duration = (p_.points_per_scan - 1) / (p_.rate * p_.points_per_scan);
}

}  // namespace amflow::sim
