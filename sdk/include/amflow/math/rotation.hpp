#pragma once
/// @file
/// Rotation helpers (Eigen only): ZYX Euler angles, SO(3) exp/log, rotation 6D.
///
/// Conventions: eta = (roll, pitch, yaw) with R = Rz(yaw) * Ry(pitch) * Rx(roll);
/// amflow's rot6d is the first two *columns* of R stacked, (r11 r21 r31 r12 r22
/// r32): Zhou et al. 2019's definition, and what amflow's datasets, policy
/// representation and checkpoints use.
///
/// The Diffusion Policy and UMI code bases use pytorch3d's
/// `matrix_to_rotation_6d`, which takes the first two *rows*, (r11 r12 r13 r21
/// r22 r23), and whose `rotation_6d_to_matrix` stacks the Gram-Schmidt vectors
/// as rows: the transpose of amflow's. Values copied across without the
/// functions `rotation_to_rot6d_pytorch3d` / `rot6d_pytorch3d_to_rotation`
/// below would transpose (invert) every rotation; every place where rot6d
/// data enters or leaves amflow converts with them (tests/test_sdk.cpp pins
/// both conventions to numbers).

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace amflow::math {

/// The rigid transform of a position and an orientation (normalised here).
inline Eigen::Isometry3d to_isometry(const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = q.normalized().toRotationMatrix();
  T.translation() = p;
  return T;
}

/// Skew-symmetric matrix: skew(a) * b == a.cross(b).
inline Eigen::Matrix3d skew(const Eigen::Vector3d& a) {
  Eigen::Matrix3d s;
  s << 0, -a.z(), a.y(), a.z(), 0, -a.x(), -a.y(), a.x(), 0;
  return s;
}

/// R = Rz(yaw) Ry(pitch) Rx(roll) from eta = (roll, pitch, yaw).
inline Eigen::Matrix3d euler_zyx_to_rotation(const Eigen::Vector3d& eta) {
  return (Eigen::AngleAxisd(eta.z(), Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(eta.y(), Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(eta.x(), Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

/// eta = (roll, pitch, yaw) of R, pitch in [-pi/2, pi/2].
inline Eigen::Vector3d rotation_to_euler_zyx(const Eigen::Matrix3d& R) {
  const double pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
  const double roll = std::atan2(R(2, 1), R(2, 2));
  const double yaw = std::atan2(R(1, 0), R(0, 0));
  return {roll, pitch, yaw};
}

/// Wraps an angle to (-pi, pi].
inline double wrap_angle(double a) {
  a = std::fmod(a + M_PI, 2.0 * M_PI);
  if (a <= 0) a += 2.0 * M_PI;
  return a - M_PI;
}

/// SO(3) exponential: rotation by angle |w| about w/|w|.
inline Eigen::Matrix3d so3_exp(const Eigen::Vector3d& w) {
  const double th = w.norm();
  if (th < 1e-12) return Eigen::Matrix3d::Identity() + skew(w);
  return Eigen::AngleAxisd(th, w / th).toRotationMatrix();
}

/// SO(3) logarithm: the rotation vector of R, angle in [0, pi].
inline Eigen::Vector3d so3_log(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.axis() * aa.angle();
}

/// First two columns of R, stacked: (r11, r21, r31, r12, r22, r32).
inline Eigen::Matrix<double, 6, 1> rotation_to_rot6d(const Eigen::Matrix3d& R) {
  Eigen::Matrix<double, 6, 1> d;
  d << R.col(0), R.col(1);
  return d;
}

/// Gram-Schmidt back to a rotation; tolerates unnormalised, non-orthogonal input.
inline Eigen::Matrix3d rot6d_to_rotation(const Eigen::Matrix<double, 6, 1>& d) {
  const Eigen::Vector3d a1 = d.head<3>(), a2 = d.tail<3>();
  const Eigen::Vector3d b1 = a1.normalized();
  const Eigen::Vector3d b2 = (a2 - b1.dot(a2) * b1).normalized();
  Eigen::Matrix3d R;
  R << b1, b2, b1.cross(b2);
  return R;
}

/// pytorch3d's `matrix_to_rotation_6d(R)`: the first two rows of R,
/// (r11, r12, r13, r21, r22, r23) (Diffusion Policy's and UMI's rot6d).
inline Eigen::Matrix<double, 6, 1> rotation_to_rot6d_pytorch3d(const Eigen::Matrix3d& R) {
  return rotation_to_rot6d(R.transpose());
}

/// pytorch3d's `rotation_6d_to_matrix(d)`: Gram-Schmidt on the two halves,
/// stacked as the rows of R.
inline Eigen::Matrix3d rot6d_pytorch3d_to_rotation(const Eigen::Matrix<double, 6, 1>& d) {
  return rot6d_to_rotation(d).transpose();
}

}  // namespace amflow::math
