#pragma once
// Frame conventions and small rotation helpers of the converters (Eigen,
// C++17). Private to the library.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "amflow/ros_bridge/types.hpp"

namespace amflow::ros_bridge::detail {

// C maps an amflow (ENU / FLU) vector into the ROS convention; all are
// signed permutations, so C^-1 = C^T.
inline Eigen::Matrix3d world_matrix(WorldConvention c) {
  Eigen::Matrix3d m = Eigen::Matrix3d::Identity();
  if (c == WorldConvention::kNed) m << 0, 1, 0, 1, 0, 0, 0, 0, -1;  // (x,y,z) -> (y,x,-z)
  return m;
}
inline Eigen::Matrix3d body_matrix(BodyConvention c) {
  Eigen::Matrix3d m = Eigen::Matrix3d::Identity();
  if (c == BodyConvention::kFrd) m.diagonal() << 1, -1, -1;  // (x,y,z) -> (x,-y,-z)
  return m;
}

inline Eigen::Vector3d vec(const Vec3& v) { return {v[0], v[1], v[2]}; }
inline Vec3 arr(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }
inline Eigen::Quaterniond quat(const Quat& q) { return {q.w, q.x, q.y, q.z}; }
inline Quat plain(const Eigen::Quaterniond& q) { return {q.w(), q.x(), q.y(), q.z()}; }

// R' = A R B^T for a rotation from frame B's convention to A's; returns q
// itself (bit-exact) when both are identities, so default round trips are
// lossless.
inline Quat map_rotation(const Quat& q, const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  if (a.isIdentity(0.0) && b.isIdentity(0.0)) return q;
  Eigen::Quaterniond r(
      Eigen::Matrix3d(a * quat(q).normalized().toRotationMatrix() * b.transpose()));
  return plain(r);
}
inline Vec3 map_vector(const Vec3& v, const Eigen::Matrix3d& a) {
  if (a.isIdentity(0.0)) return v;
  return arr(a * vec(v));
}

// ZYX Euler (roll, pitch, yaw) <-> rotation: R = Rz(yaw) Ry(pitch) Rx(roll).
inline Eigen::Matrix3d euler_zyx_to_matrix(const Vec3& eta) {
  return (Eigen::AngleAxisd(eta[2], Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(eta[1], Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(eta[0], Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}
// Pitch in [-pi/2, pi/2], roll and yaw in (-pi, pi].
inline Vec3 matrix_to_euler_zyx(const Eigen::Matrix3d& r) {
  const double pitch = std::asin(std::clamp(-r(2, 0), -1.0, 1.0));
  const double roll = std::atan2(r(2, 1), r(2, 2));
  const double yaw = std::atan2(r(1, 0), r(0, 0));
  return {roll, pitch, yaw};
}

}  // namespace amflow::ros_bridge::detail
