#include "odometry_metrics.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "amflow/math/rotation.hpp"

namespace amflow::eval {

namespace {
Eigen::Isometry3d pose(const Eigen::Vector3d& p, const Eigen::Vector3d& eta) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = math::euler_zyx_to_rotation(eta);
  T.translation() = p;
  return T;
}
}  // namespace

OdometryReport evaluate_odometry(const std::vector<OdometrySample>& s, double rpe_distance,
                                 double hover_speed) {
  OdometryReport r;
  r.samples = s.size();
  if (s.empty()) return r;
  std::vector<double> dist(s.size(), 0.0);
  double se = 0.0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const double e = (s[i].p_est - s[i].p_gt).norm();
    se += e * e;
    r.ate_max = std::max(r.ate_max, e);
    if (i > 0) dist[i] = dist[i - 1] + (s[i].p_gt - s[i - 1].p_gt).norm();
    const Eigen::Matrix3d dR = math::euler_zyx_to_rotation(s[i].eta_gt).transpose() *
                               math::euler_zyx_to_rotation(s[i].eta_est);
    const Eigen::Vector3d de = math::rotation_to_euler_zyx(dR);
    r.max_roll_pitch_error = std::max(r.max_roll_pitch_error, std::hypot(de.x(), de.y()));
    r.max_yaw_error =
        std::max(r.max_yaw_error, std::abs(math::wrap_angle(s[i].eta_est.z() - s[i].eta_gt.z())));
    if (s[i].flags & 2u) ++r.degenerate_samples;
    if (s[i].flags & 1u) ++r.unreliable_samples;
  }
  r.ate_rmse = std::sqrt(se / static_cast<double>(s.size()));
  r.distance = dist.back();
  r.final_error = (s.back().p_est - s.back().p_gt).norm();
  r.final_drift_percent = r.distance > 0 ? 100.0 * r.final_error / r.distance : 0.0;
  // RPE: from every 20th sample, to where 10 m more have been flown.
  double sum = 0.0;
  std::size_t j = 0;
  for (std::size_t i = 0; i < s.size(); i += 20) {
    j = std::max(j, i);
    while (j < s.size() && dist[j] - dist[i] < rpe_distance) ++j;
    if (j >= s.size()) break;
    const Eigen::Isometry3d dg =
        pose(s[i].p_gt, s[i].eta_gt).inverse() * pose(s[j].p_gt, s[j].eta_gt);
    const Eigen::Isometry3d de =
        pose(s[i].p_est, s[i].eta_est).inverse() * pose(s[j].p_est, s[j].eta_est);
    const double e = (dg.inverse() * de).translation().norm();
    sum += e;
    r.rpe_max = std::max(r.rpe_max, e);
    ++r.rpe_pairs;
  }
  r.rpe_mean = r.rpe_pairs ? sum / static_cast<double>(r.rpe_pairs) : 0.0;
  // Hover: 1 s windows (from every 10th sample) in which the vehicle stays slow.
  std::vector<std::size_t> next_fast(s.size() + 1, s.size());
  for (std::size_t i = s.size(); i-- > 0;)
    next_fast[i] = s[i].v_gt.norm() >= hover_speed ? i : next_fast[i + 1];
  double sh = 0.0;
  std::size_t k = 0;
  for (std::size_t i = 0; i < s.size(); i += 10) {
    k = std::max(k, i);
    while (k < s.size() && s[k].t - s[i].t < 1.0) ++k;
    if (k >= s.size()) break;
    if (next_fast[i] <= k) continue;  // moved within the window
    const double e = ((s[k].p_est - s[i].p_est) - (s[k].p_gt - s[i].p_gt)).norm();
    sh += e * e;
    r.hover_1s_max = std::max(r.hover_1s_max, e);
    ++r.hover_windows;
  }
  r.hover_1s_rms = r.hover_windows ? std::sqrt(sh / static_cast<double>(r.hover_windows)) : 0.0;
  return r;
}

}  // namespace amflow::eval
