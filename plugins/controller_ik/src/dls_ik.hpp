#pragma once
/// @file
/// Damped-least-squares inverse kinematics of the arm on a given (measured)
/// base pose: the arm half of the decoupled IK baseline. Plain class, no
/// engine code.

#include <Eigen/Core>
#include <array>

#include "amflow/arm/arm_description.hpp"
#include "amflow/arm/arm_jacobian.hpp"

namespace amflow::ik {

/// Tuning of DlsIk.
struct DlsIkOptions {
  double damping = 0.05;            ///< lambda of the DLS step (rad-scaled), dimensionless
  int iterations = 5;               ///< Gauss-Newton/DLS steps per solve
  double position_weight = 1.0;     ///< weight of the EE position residual, 1/m
  double orientation_weight = 0.3;  ///< weight of the EE orientation residual, 1/rad
  /// Weight of q - q0 (keeps the redundant/unreachable directions near the
  /// nominal posture), 1/rad.
  double posture_weight = 0.005;
  double max_step = 0.3;  ///< largest joint change per iteration, rad (trust region)
};

/// Result of one DlsIk::solve.
struct DlsIkResult {
  double position_error = 0.0;     ///< |p_ee(q) - p_des| at the returned q, m
  double orientation_error = 0.0;  ///< geodesic angle between R_ee(q) and R_des, rad
  bool finite = true;              ///< false if the iteration produced a non-finite value
};

/// Solves min_q w_p^2 |p(q) - p_des|^2 + w_o^2 |log(R_des^T R(q))|^2 +
/// w_q^2 |q - q0|^2 over the arm joints q (base pose fixed), inside the joint
/// limits, by a few damped Gauss-Newton (DLS) steps projected onto the limits.
class DlsIk {
 public:
  /// @param arm arm description (copied: kinematics and limits)
  /// @param q0  nominal posture, rad (size arm.dof())
  /// @throws std::invalid_argument if q0 has the wrong size or arm.dof() is
  ///         larger than arm::kMaxJacobianDof.
  DlsIk(const arm::ArmDescription& arm, const std::vector<double>& q0, DlsIkOptions options = {});

  int dof() const { return dof_; }
  const DlsIkOptions& options() const { return options_; }

  /// Iterates from `q` (in/out, dof() values, rad) towards the EE target.
  /// The base pose is p (world, m) and eta (ZYX roll, pitch, yaw, rad). On a
  /// non-finite iterate `q` is left at the last finite, in-limit value and
  /// `finite` is false. @note real-time safe (no allocation).
  DlsIkResult solve(const Eigen::Vector3d& p, const Eigen::Vector3d& eta,
                    const Eigen::Vector3d& p_des, const Eigen::Matrix3d& R_des, double* q) const;

  /// Clamps q (dof() values) into the joint limits.
  void clamp_to_limits(double* q) const;
  double lower(int i) const { return lower_[static_cast<std::size_t>(i)]; }
  double upper(int i) const { return upper_[static_cast<std::size_t>(i)]; }

 private:
  int dof_;
  arm::WholeBodyKinematics kin_;
  DlsIkOptions options_;
  std::array<double, arm::kMaxJacobianDof> lower_{}, upper_{}, q0_{};
};

}  // namespace amflow::ik
