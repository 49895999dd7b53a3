#pragma once
/// @file
/// The last line of defence of a controller: its command is finite and
/// within the actuator limits, whatever its law computed.

#include <Eigen/Core>
#include <limits>

namespace amflow::control {

/// Limits of a WholeBodyCommand. Each force/torque component is clamped to
/// +/- its bound, then the vector to its norm bound (direction kept).
struct CommandLimits {
  Eigen::Vector3d max_force = Eigen::Vector3d::Constant(15.0);       ///< per component, N
  double max_force_norm = std::numeric_limits<double>::infinity();   ///< N
  Eigen::Vector3d max_torque = Eigen::Vector3d::Constant(3.0);       ///< per component, N m
  double max_torque_norm = std::numeric_limits<double>::infinity();  ///< N m
};

/// Clamps f, tau and q[0..dof) in place: a non-finite f or tau component
/// becomes 0 (hover, no torque), a non-finite q[i] becomes q_safe[i]; each
/// q[i] is clamped to [q_lower[i], q_upper[i]]. Returns whether anything
/// changed (a controller counts it: its law produced something it must not).
/// @note real-time safe.
bool clamp_command(Eigen::Vector3d& f, Eigen::Vector3d& tau, double* q, const double* q_safe,
                   const double* q_lower, const double* q_upper, int dof,
                   const CommandLimits& limits);

}  // namespace amflow::control
