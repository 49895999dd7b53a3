#pragma once
/// @file
/// The LIO filter state on its manifold, its error-state layout and the
/// boxplus / boxminus operators (FAST-LIO2's formulation, our own code).
///
/// x = (R, p, R_IL, t_IL, v, b_g, b_a, g) with
///   R    world_R_imu (SO(3)),            p    IMU position in world, m,
///   R_IL imu_R_lidar (SO(3)),            t_IL LiDAR origin in the IMU frame, m,
///   v    IMU velocity in world, m/s,     b_g  gyro bias, rad/s,  b_a accel bias, m/s^2,
///   g    gravity in world, m/s^2, on the sphere S2 of radius |g| (its norm
///        never changes: a 2-dof perturbation in the tangent plane).
/// Error state (dimension kDim = 23), in this order (the LiDAR residual only
/// touches the first 12 entries, which the update exploits):
///   [dtheta(3) dp(3) dtheta_IL(3) dt_IL(3) dv(3) db_g(3) db_a(3) dg(2)].
/// Rotations are perturbed on the right: R [+] d = R Exp(d).

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace amflow::lio {

inline constexpr int kDim = 23;
/// Offsets of each block in the error state.
namespace idx {
inline constexpr int kRot = 0, kPos = 3, kExtRot = 6, kExtPos = 9, kVel = 12, kBg = 15, kBa = 18,
                     kGrav = 21;
}  // namespace idx

using ErrorVector = Eigen::Matrix<double, kDim, 1>;
using Covariance = Eigen::Matrix<double, kDim, kDim>;

/// An orthonormal basis (3x2) of the plane tangent to the sphere at g: a
/// fixed function of g, so the same g always gets the same basis.
Eigen::Matrix<double, 3, 2> s2_basis(const Eigen::Vector3d& g);
/// g [+] d = Exp(B(g) d) g (rotation about an axis perpendicular to g: |g| kept).
Eigen::Vector3d s2_plus(const Eigen::Vector3d& g, const Eigen::Vector2d& d);
/// a [-] b: the d with b [+] d == a (the minimal rotation from b to a in B(b)).
Eigen::Vector2d s2_minus(const Eigen::Vector3d& a, const Eigen::Vector3d& b);
/// d(g [+] d)/dd at d = 0: -skew(g) B(g) (3x2).
Eigen::Matrix<double, 3, 2> s2_plus_jacobian(const Eigen::Vector3d& g);

struct State {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  Eigen::Matrix3d R_IL = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t_IL = Eigen::Vector3d::Zero();
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
  Eigen::Vector3d bg = Eigen::Vector3d::Zero();
  Eigen::Vector3d ba = Eigen::Vector3d::Zero();
  Eigen::Vector3d g{0.0, 0.0, -9.81};

  /// x [+] d.
  State plus(const ErrorVector& d) const;
  /// x [-] y: the d with y.plus(d) == x.
  ErrorVector minus(const State& y) const;
  bool finite() const;
};

}  // namespace amflow::lio
