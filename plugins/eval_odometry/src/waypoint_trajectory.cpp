#include "waypoint_trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace amflow::eval {

WaypointTrajectory::WaypointTrajectory(const std::vector<double>& w, double max_speed,
                                       double max_yaw_rate, double start_time, double dwell) {
  if (w.size() % 4 != 0 || w.size() < 8)
    throw std::invalid_argument(
        "waypoints: need at least 2 waypoints of 4 numbers (x, y, z, yaw), got " +
        std::to_string(w.size()) + " numbers");
  if (!(max_speed > 0) || !(max_yaw_rate > 0))
    throw std::invalid_argument("max_speed and max_yaw_rate must be > 0");
  for (std::size_t i = 0; i < w.size(); i += 4) {
    if (!std::isfinite(w[i]) || !std::isfinite(w[i + 1]) || !std::isfinite(w[i + 2]) ||
        !std::isfinite(w[i + 3]))
      throw std::invalid_argument("waypoints: waypoint " + std::to_string(i / 4) +
                                  " is not finite");
    wp_.push_back({Eigen::Vector3d(w[i], w[i + 1], w[i + 2]), w[i + 3]});
  }
  double t = start_time;
  for (std::size_t i = 0; i + 1 < wp_.size(); ++i) {
    const double L = (wp_[i + 1].p - wp_[i].p).norm();
    const double dyaw = std::abs(wp_[i + 1].yaw - wp_[i].yaw);
    const double T = std::max({1.875 * L / max_speed, 1.875 * dyaw / max_yaw_rate, 0.5});
    times_.push_back(t);
    times_.push_back(t + T);
    t += T + dwell;
    length_ += L;
  }
}

TrajectorySample WaypointTrajectory::sample(double t) const {
  TrajectorySample s;
  const std::size_t legs = wp_.size() - 1;
  std::size_t i = 0;
  while (i + 1 < legs && t >= times_[2 * (i + 1)]) ++i;
  const double t0 = times_[2 * i], t1 = times_[2 * i + 1];
  const Wp &a = wp_[i], &b = wp_[i + 1];
  if (t <= t0) {
    s.p = a.p;
    s.yaw = a.yaw;
    return s;
  }
  if (t >= t1) {
    s.p = b.p;
    s.yaw = b.yaw;
    return s;
  }
  const double T = t1 - t0, u = (t - t0) / T;
  const double sp = u * u * u * (10 - 15 * u + 6 * u * u);  // min-jerk position profile
  const double sv = 30 * u * u * (1 - u) * (1 - u) / T;
  s.p = a.p + sp * (b.p - a.p);
  s.v = sv * (b.p - a.p);
  s.yaw = a.yaw + sp * (b.yaw - a.yaw);
  s.yaw_rate = sv * (b.yaw - a.yaw);
  return s;
}

}  // namespace amflow::eval
