#include "human_demo.hpp"

#include <algorithm>
#include <cmath>

#include "amflow/math/rotation.hpp"
#include "scripted_insertion.hpp"

namespace amflow::task {
namespace {

Eigen::Isometry3d blend(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, double s) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = (1 - s) * a.translation() + s * b.translation();
  T.linear() =
      Eigen::Quaterniond(a.linear()).slerp(s, Eigen::Quaterniond(b.linear())).toRotationMatrix();
  return T;
}

using Sinusoids = std::array<std::array<double, 3>, 6>;

// Three sinusoids per axis: frequencies uniform in [f_lo, f_hi] Hz (all
// drawn first), then phases uniform in [0, 2 pi).
void draw_sinusoids(Rng& rng, double f_lo, double f_hi, Sinusoids& freq, Sinusoids& phase) {
  for (auto& f : freq)
    for (double& v : f) v = rng.uniform(f_lo, f_hi);
  for (auto& f : phase)
    for (double& v : f) v = rng.uniform(0.0, 2.0 * M_PI);
}

// Moves T by three sinusoids per axis (x, y, z, rx, ry, rz) at time s since
// the start: position amplitude `pos`, angle amplitude `ang` per sinusoid.
void add_sinusoids(Eigen::Isometry3d& T, const Sinusoids& freq, const Sinusoids& phase, double s,
                   double pos, double ang) {
  Eigen::Matrix<double, 6, 1> n = Eigen::Matrix<double, 6, 1>::Zero();
  for (int a = 0; a < 6; ++a)
    for (int k = 0; k < 3; ++k) n(a) += std::sin(2.0 * M_PI * freq[a][k] * s + phase[a][k]);
  T.translation() += pos * n.head<3>();
  T.linear() = math::so3_exp(ang * n.tail<3>()) * T.linear();
}

}  // namespace

HumanDemonstration::HumanDemonstration(const HumanDemoParams& p, Rng& rng, double t0,
                                       const Eigen::Isometry3d& ee_start,
                                       const Eigen::Vector3d& tool_offset,
                                       const Eigen::Isometry3d& hole_frame)
    : start_(ee_start), t0_(t0) {
  const Eigen::Matrix3d R = hole_frame.linear();
  const Eigen::Vector3d axis = R.col(0);
  auto ee_for_tip = [&](const Eigen::Matrix3d& Ree, const Eigen::Vector3d& tip) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Ree;
    T.translation() = tip - Ree * tool_offset;
    return T;
  };
  // Fixed draw order (a seed's demonstration depends on nothing else).
  const double delay = rng.uniform(p.delay_min, p.delay_max);
  const double standoff = rng.uniform(p.standoff_min, p.standoff_max);
  const double speed = rng.uniform(p.speed_min, p.speed_max);
  const double align = rng.uniform(p.align_min, p.align_max);
  const double hold = rng.uniform(p.hold_min, p.hold_max);
  const double depth = rng.uniform(p.depth_min, p.depth_max);
  const double insert_speed = rng.uniform(p.insert_speed_min, p.insert_speed_max);
  const Eigen::Vector3d aim_err =
      R * Eigen::Vector3d(rng.normal(0, p.aim_sigma_axial), rng.normal(0, p.aim_sigma),
                          rng.normal(0, p.aim_sigma));
  const Eigen::Vector3d aim_rot(rng.normal(0, p.aim_angle_sigma), rng.normal(0, p.aim_angle_sigma),
                                rng.normal(0, p.aim_angle_sigma));
  const double bow = rng.uniform(0.0, p.bow_max);
  const double bow_dir = rng.uniform(0.0, 2.0 * M_PI);
  draw_sinusoids(rng, 0.5, 3.0, freq_, phase_);
  tremor_ = p.tremor / std::sqrt(3.0);
  tremor_angle_ = p.tremor_angle / std::sqrt(3.0);
  insert_scale_ = p.tremor_insert_scale;
  if (p.wobble > 0.0 || p.wobble_angle > 0.0) {  // drawn last: without it, nothing changes
    draw_sinusoids(rng, 0.2, 0.8, wobble_freq_, wobble_phase_);
    wobble_ = p.wobble / std::sqrt(3.0);
    wobble_angle_ = p.wobble_angle / std::sqrt(3.0);
  }

  pre_ = ee_for_tip(R, hole_frame.translation() - standoff * axis);
  final_ = ee_for_tip(R, hole_frame.translation() + depth * axis);
  const Eigen::Matrix3d R_aim = math::so3_exp(aim_rot) * R;
  aimed_ = ee_for_tip(R_aim, hole_frame.translation() - standoff * axis + aim_err);
  // The bow is across the reach direction.
  const Eigen::Vector3d d = aimed_.translation() - start_.translation();
  Eigen::Vector3d u = d.cross(Eigen::Vector3d::UnitZ());
  if (u.norm() < 1e-9) u = Eigen::Vector3d::UnitY();
  u.normalize();
  const Eigen::Vector3d v = d.normalized().cross(u).normalized();
  bow_ = bow * (std::cos(bow_dir) * u + std::sin(bow_dir) * v);

  t_reach_ = t0_ + delay;
  t_reach_end_ = t_reach_ + std::max(p.min_reach_time, d.norm() / speed);
  t_align_end_ = t_reach_end_ + align;
  t_insert_start_ = t_align_end_ + hold;
  t_insert_end_ = t_insert_start_ + (standoff + depth) / insert_speed;
}

Eigen::Isometry3d HumanDemonstration::nominal(double t) const {
  if (t <= t_reach_) return start_;
  if (t < t_reach_end_) {
    const double s = min_jerk((t - t_reach_) / (t_reach_end_ - t_reach_));
    Eigen::Isometry3d T = blend(start_, aimed_, s);
    T.translation() += std::sin(M_PI * s) * bow_;
    return T;
  }
  if (t < t_align_end_)
    return blend(aimed_, pre_, min_jerk((t - t_reach_end_) / (t_align_end_ - t_reach_end_)));
  if (t < t_insert_start_) return pre_;
  if (t < t_insert_end_)
    return blend(pre_, final_, min_jerk((t - t_insert_start_) / (t_insert_end_ - t_insert_start_)));
  return final_;
}

Eigen::Isometry3d HumanDemonstration::at(double t) const {
  Eigen::Isometry3d T = intended(t);
  if (wobble_ <= 0.0 && wobble_angle_ <= 0.0) return T;
  // Grows over the first half second of the reach, full while reaching,
  // fades out (raised cosine) over the visual correction, none after.
  double w = std::clamp((t - t_reach_) / 0.5, 0.0, 1.0);
  if (t >= t_align_end_)
    w = 0.0;
  else if (t > t_reach_end_)
    w *= 0.5 * (1.0 + std::cos(M_PI * (t - t_reach_end_) / (t_align_end_ - t_reach_end_)));
  if (w > 0.0)
    add_sinusoids(T, wobble_freq_, wobble_phase_, t - t0_, w * wobble_, w * wobble_angle_);
  return T;
}

Eigen::Isometry3d HumanDemonstration::intended(double t) const {
  Eigen::Isometry3d T = nominal(t);
  // Tremor fades in over the first half second (the hand at rest first) and
  // is smaller while pushing into the hole.
  double scale = std::clamp((t - t0_) / 0.5, 0.0, 1.0);
  if (t >= t_insert_start_) scale *= insert_scale_;
  if (scale > 0) add_sinusoids(T, freq_, phase_, t - t0_, scale * tremor_, scale * tremor_angle_);
  return T;
}

}  // namespace amflow::task
