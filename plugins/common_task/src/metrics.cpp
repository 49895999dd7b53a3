#include "amflow/task/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace amflow::task {

InsertionDetector::InsertionDetector(const Eigen::Vector3d& center, const Eigen::Vector3d& axis,
                                     double hole_radius, double success_depth)
    : c_(center), n_(axis.normalized()), r_(hole_radius), depth_(success_depth) {}

double InsertionDetector::depth(const Eigen::Vector3d& tip) const { return n_.dot(tip - c_); }

double InsertionDetector::radial(const Eigen::Vector3d& tip) const {
  const Eigen::Vector3d d = tip - c_;
  return (d - n_.dot(d) * n_).norm();
}

bool InsertionDetector::inserted(const Eigen::Vector3d& tip) const {
  return depth(tip) >= depth_ && radial(tip) <= r_;
}

TaskMetrics::TaskMetrics(double arm_length) : l_arm_(arm_length) {
  if (!(arm_length > 0)) throw std::invalid_argument("TaskMetrics: arm length must be > 0");
}

void TaskMetrics::add(const Eigen::Vector3d& p_ee, const Eigen::Vector3d& p_ee_des,
                      const Eigen::Vector3d& eta) {
  sum_ += (p_ee - p_ee_des).norm() / l_arm_;
  max_tilt_ = std::max(max_tilt_, std::hypot(eta.x(), eta.y()));
  ++n_;
}

double TaskMetrics::rho_ee() const { return n_ ? sum_ / static_cast<double>(n_) : 0.0; }
double tilt_from_euler(const Eigen::Vector3d& eta) {
  return std::acos(std::clamp(std::cos(eta.x()) * std::cos(eta.y()), -1.0, 1.0));
}

double TaskMetrics::u_tilt_deg() const { return max_tilt_ * 180.0 / M_PI; }

}  // namespace amflow::task
