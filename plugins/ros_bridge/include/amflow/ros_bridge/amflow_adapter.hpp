#pragma once
/// @file
/// amflow::msgs <-> the plain mirrors of types.hpp, field by field (C++20:
/// it includes the SDK). to_plain() and from_plain() are exact inverses.

#include "amflow/msgs/all.hpp"
#include "amflow/ros_bridge/types.hpp"

namespace amflow::ros_bridge {

namespace adapter_detail {
inline Vec3 v3(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }
inline Eigen::Vector3d v3(const Vec3& v) { return {v[0], v[1], v[2]}; }
inline Quat q4(const Eigen::Quaterniond& q) { return {q.w(), q.x(), q.y(), q.z()}; }
inline Eigen::Quaterniond q4(const Quat& q) { return {q.w, q.x, q.y, q.z}; }
}  // namespace adapter_detail

inline ImuData to_plain(const msgs::Imu& m) {
  using adapter_detail::v3;
  return {m.stamp.ns, v3(m.angular_velocity), v3(m.linear_acceleration)};
}
inline msgs::Imu from_plain(const ImuData& d) {
  using adapter_detail::v3;
  msgs::Imu m;
  m.stamp = Time{d.stamp_ns};
  m.angular_velocity = v3(d.angular_velocity);
  m.linear_acceleration = v3(d.linear_acceleration);
  return m;
}

inline CloudData to_plain(const msgs::PointCloud& m) {
  CloudData d;
  d.stamp_ns = m.stamp.ns;
  d.duration = m.duration;
  d.points.resize(m.points.size());
  for (std::size_t i = 0; i < m.points.size(); ++i) {
    const msgs::Point& p = m.points[i];
    d.points[i] = {p.x, p.y, p.z, p.intensity, p.time_offset, p.line};
  }
  return d;
}
/// The cloud's time_field and dropped_points are the caller's to report.
inline msgs::PointCloud from_plain(const CloudData& d) {
  msgs::PointCloud m;
  m.stamp = Time{d.stamp_ns};
  m.duration = d.duration;
  m.points.resize(d.points.size());
  for (std::size_t i = 0; i < d.points.size(); ++i) {
    const CloudPoint& p = d.points[i];
    m.points[i] = {p.x, p.y, p.z, p.intensity, p.time_offset, p.line};
  }
  return m;
}

inline ImageData to_plain(const msgs::Image& m) {
  return {m.stamp.ns, m.width, m.height, m.channels, m.data};
}
inline msgs::Image from_plain(const ImageData& d) {
  msgs::Image m;
  m.stamp = Time{d.stamp_ns};
  m.width = d.width;
  m.height = d.height;
  m.channels = d.channels;
  m.data = d.data;
  return m;
}

inline JointStateData to_plain(const msgs::JointState& m) {
  return {m.stamp.ns, m.position, m.velocity, m.reference};
}
inline msgs::JointState from_plain(const JointStateData& d) {
  msgs::JointState m;
  m.stamp = Time{d.stamp_ns};
  m.position = d.position;
  m.velocity = d.velocity;
  m.reference = d.reference;
  return m;
}

inline PoseData to_plain(const msgs::Pose& m) {
  return {m.stamp.ns, adapter_detail::v3(m.position), adapter_detail::q4(m.orientation)};
}
inline msgs::Pose from_plain(const PoseData& d) {
  msgs::Pose m;
  m.stamp = Time{d.stamp_ns};
  m.position = adapter_detail::v3(d.position);
  m.orientation = adapter_detail::q4(d.orientation);
  return m;
}

inline BaseStateData to_plain(const msgs::BaseState& m) {
  using adapter_detail::v3;
  return {m.stamp.ns, v3(m.p), v3(m.v), v3(m.eta), v3(m.omega), m.flags};
}
inline msgs::BaseState from_plain(const BaseStateData& d) {
  using adapter_detail::v3;
  msgs::BaseState m;
  m.stamp = Time{d.stamp_ns};
  m.p = v3(d.p);
  m.v = v3(d.v);
  m.eta = v3(d.eta);
  m.omega = v3(d.omega);
  m.flags = d.flags;
  return m;
}

inline EePlanData to_plain(const msgs::EePlan& m) {
  EePlanData d;
  d.stamp_ns = m.stamp.ns;
  for (const auto& w : m.waypoints)
    d.waypoints.push_back({w.t.ns, adapter_detail::v3(w.position),
                           adapter_detail::q4(w.orientation), w.gripper_width});
  return d;
}
inline msgs::EePlan from_plain(const EePlanData& d) {
  msgs::EePlan m;
  m.stamp = Time{d.stamp_ns};
  for (const auto& w : d.waypoints) {
    msgs::EeWaypoint e;
    e.t = Time{w.t_ns};
    e.position = adapter_detail::v3(w.position);
    e.orientation = adapter_detail::q4(w.orientation);
    e.gripper_width = w.gripper_width;
    m.waypoints.push_back(e);
  }
  return m;
}

inline WholeBodyCommandData to_plain(const msgs::WholeBodyCommand& m) {
  using adapter_detail::v3;
  return {m.stamp.ns, v3(m.f), v3(m.tau), m.q_ref, m.gripper_width};
}
inline msgs::WholeBodyCommand from_plain(const WholeBodyCommandData& d) {
  using adapter_detail::v3;
  msgs::WholeBodyCommand m;
  m.stamp = Time{d.stamp_ns};
  m.f = v3(d.f);
  m.tau = v3(d.tau);
  m.q_ref = d.q_ref;
  m.gripper_width = d.gripper_width;
  return m;
}

}  // namespace amflow::ros_bridge
