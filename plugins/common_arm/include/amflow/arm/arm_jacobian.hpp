#pragma once
/// @file
/// Analytic derivatives of the whole-body forward kinematics (paper eq.
/// whole_body_fk) with respect to the base position p, the base ZYX Euler
/// angles eta and the joint angles q, and the end-effector orientation
/// residual used by the whole-body MPC.
///
/// Orientation residual: e = log(R_d^T R) (SO(3) logarithm, rad, expressed in
/// the *desired* EE frame). It is zero iff R == R_d, smooth for rotation
/// angles |e| < pi, free of the Euler-angle gimbal singularity, and its squared
/// norm is the squared geodesic angle. Its derivative w.r.t. a world-frame
/// rotation perturbation R <- exp([d]x) R is Jr^{-1}(e) R^T.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>

#include "amflow/arm/arm_description.hpp"

namespace amflow::arm {

/// The largest arm the fixed-size (allocation-free) Jacobian code handles.
inline constexpr int kMaxJacobianDof = 8;

/// Columns of a whole-body Jacobian: [p (3), eta (3), q (dof)].
using WholeBodyJacobian =
    Eigen::Matrix<double, 3, Eigen::Dynamic, Eigen::ColMajor, 3, 6 + kMaxJacobianDof>;

/// Whole-body FK and its first derivatives at one (p, eta, q).
struct WholeBodyFkDerivatives {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();      ///< p_E in world, m
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  ///< world_R_ee
  /// d p_E / d[p, eta, q]: 3 x (6 + dof), m/m, m/rad.
  WholeBodyJacobian d_position;
  /// World-frame angular Jacobian: the EE rotation moves as
  /// R_E <- exp([J dz]x) R_E for a small change dz of [p, eta, q]; 3 x (6 + dof).
  WholeBodyJacobian d_rotation;
};

/// Precomputed whole-body kinematics of one arm. Construction copies the fixed
/// transforms of `arm` (so the description need not outlive it); evaluation
/// is allocation-free.
class WholeBodyKinematics {
 public:
  /// @throws std::invalid_argument if arm.dof() > kMaxJacobianDof.
  explicit WholeBodyKinematics(const ArmDescription& arm);

  int dof() const { return dof_; }

  /// World → EE pose and its derivatives. `q` points to dof() joint angles (rad).
  /// @note real-time safe (no allocation).
  void evaluate(const Eigen::Vector3d& p, const Eigen::Vector3d& eta, const double* q,
                WholeBodyFkDerivatives* out) const;

 private:
  int dof_ = 0;
  Eigen::Isometry3d mount_;
  std::array<Eigen::Isometry3d, kMaxJacobianDof> joint_offset_;
  std::array<Eigen::Vector3d, kMaxJacobianDof> axis_;
  Eigen::Isometry3d ee_offset_;
};

/// E(eta): maps ZYX Euler rates (roll, pitch, yaw rates) to the world-frame
/// angular velocity, omega_W = E(eta) * eta_dot. Columns: Rz Ry e_x, Rz e_y, e_z.
Eigen::Matrix3d euler_zyx_rates_to_world(const Eigen::Vector3d& eta);

/// Inverse right Jacobian of SO(3): log(exp(phi) exp(d)) = phi + Jr^{-1}(phi) d + O(d^2).
/// Valid for |phi| < pi.
Eigen::Matrix3d so3_right_jacobian_inverse(const Eigen::Vector3d& phi);

/// EE orientation residual e = log(R_des^T R) (rad). If `d_world` is not null
/// it receives d e / d theta_W = Jr^{-1}(e) R^T for R <- exp([theta_W]x) R.
Eigen::Vector3d orientation_residual(const Eigen::Matrix3d& R_des, const Eigen::Matrix3d& R,
                                     Eigen::Matrix3d* d_world = nullptr);

}  // namespace amflow::arm
