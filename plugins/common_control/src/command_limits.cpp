#include "amflow/control/command_limits.hpp"

#include <algorithm>
#include <cmath>

namespace amflow::control {

namespace {
bool clamp_vector(Eigen::Vector3d& v, const Eigen::Vector3d& bound, double norm_bound) {
  bool changed = false;
  for (int i = 0; i < 3; ++i) {
    double x = std::isfinite(v(i)) ? v(i) : 0.0;
    x = std::clamp(x, -bound(i), bound(i));
    changed |= !(x == v(i));
    v(i) = x;
  }
  const double n = v.norm();
  if (n > norm_bound) {
    v *= norm_bound / n;
    changed = true;
  }
  return changed;
}
}  // namespace

bool clamp_command(Eigen::Vector3d& f, Eigen::Vector3d& tau, double* q, const double* q_safe,
                   const double* q_lower, const double* q_upper, int dof,
                   const CommandLimits& limits) {
  bool changed = clamp_vector(f, limits.max_force, limits.max_force_norm);
  changed |= clamp_vector(tau, limits.max_torque, limits.max_torque_norm);
  for (int i = 0; i < dof; ++i) {
    double x = std::isfinite(q[i]) ? q[i] : q_safe[i];
    if (!std::isfinite(x)) x = 0.5 * (q_lower[i] + q_upper[i]);
    x = std::clamp(x, q_lower[i], q_upper[i]);
    changed |= !(x == q[i]);
    q[i] = x;
  }
  return changed;
}

}  // namespace amflow::control
