// sensor_msgs/JointState, geometry_msgs/PoseStamped, nav_msgs/Odometry,
// nav_msgs/Path, the whole-body command (WrenchStamped + JointState), tf and
// /clock.

#include <string>

#include "amflow/ros_bridge/convert.hpp"
#include "frames.hpp"

namespace amflow::ros_bridge {
namespace {

bool fail(std::string* why, const std::string& text) {
  if (why) *why = text;
  return false;
}

void put(const Vec3& v, geometry_msgs::Point* out) {
  out->x = v[0];
  out->y = v[1];
  out->z = v[2];
}
void put(const Vec3& v, geometry_msgs::Vector3* out) {
  out->x = v[0];
  out->y = v[1];
  out->z = v[2];
}
void put(const Quat& q, geometry_msgs::Quaternion* out) {
  out->w = q.w;
  out->x = q.x;
  out->y = q.y;
  out->z = q.z;
}
Vec3 get(const geometry_msgs::Point& p) { return {p.x, p.y, p.z}; }
Vec3 get(const geometry_msgs::Vector3& p) { return {p.x, p.y, p.z}; }
Quat get(const geometry_msgs::Quaternion& q) { return {q.w, q.x, q.y, q.z}; }

bool joint_names(std::size_t n, const ResolvedOptions& o, std::vector<std::string>* out,
                 const char* what, std::string* why) {
  const auto& names = o.raw.joint_names;
  if (!names.empty() && names.size() != n)
    return fail(why, std::string(what) + ": " + std::to_string(n) + " joints, but " +
                         std::to_string(names.size()) + " joint_names are configured");
  out->resize(n);
  for (std::size_t i = 0; i < n; ++i)
    (*out)[i] = names.empty() ? "joint" + std::to_string(i) : names[i];
  return true;
}

// A pose in world: position through W, rotation W R C^T with C the child's
// (body) convention.
void pose_to_ros(const Vec3& p, const Quat& q, const ResolvedOptions& o, geometry_msgs::Pose* out) {
  const Eigen::Matrix3d w = detail::world_matrix(o.world);
  put(detail::map_vector(p, w), &out->position);
  put(detail::map_rotation(q, w, detail::body_matrix(o.body)), &out->orientation);
}
void pose_from_ros(const geometry_msgs::Pose& in, const ResolvedOptions& o, Vec3* p, Quat* q) {
  const Eigen::Matrix3d wt = detail::world_matrix(o.world).transpose();
  *p = detail::map_vector(get(in.position), wt);
  *q = detail::map_rotation(get(in.orientation), wt, detail::body_matrix(o.body).transpose());
}

}  // namespace

// ------------------------------------------------------------- JointState

bool to_ros(const JointStateData& in, const ResolvedOptions& o, sensor_msgs::JointState* out,
            std::string* why) {
  if (!in.velocity.empty() && in.velocity.size() != in.position.size())
    return fail(why, "sensor_msgs/JointState: " + std::to_string(in.position.size()) +
                         " positions but " + std::to_string(in.velocity.size()) + " velocities");
  if (!to_ros_time(in.stamp_ns, o, &out->header.stamp, why)) return false;
  out->header.frame_id.clear();
  if (!joint_names(in.position.size(), o, &out->name, "sensor_msgs/JointState", why)) return false;
  out->position = in.position;
  out->velocity = in.velocity;
  out->effort.clear();
  return true;
}

bool to_ros_reference(const JointStateData& in, const ResolvedOptions& o,
                      sensor_msgs::JointState* out, std::string* why) {
  if (!to_ros_time(in.stamp_ns, o, &out->header.stamp, why)) return false;
  out->header.frame_id.clear();
  if (!joint_names(in.reference.size(), o, &out->name, "sensor_msgs/JointState (references)", why))
    return false;
  out->position = in.reference;
  out->velocity.clear();
  out->effort.clear();
  return true;
}

bool from_ros(const sensor_msgs::JointState& in, const ResolvedOptions& o, JointStateData* out,
              std::string* why) {
  if (!in.velocity.empty() && in.velocity.size() != in.position.size())
    return fail(why, "sensor_msgs/JointState: " + std::to_string(in.position.size()) +
                         " positions but " + std::to_string(in.velocity.size()) + " velocities");
  out->stamp_ns = from_ros_time(in.header.stamp, o);
  out->position = in.position;
  out->velocity = in.velocity;
  out->reference.clear();
  return true;
}

// ---------------------------------------------------------------- Pose

bool to_ros(const PoseData& in, const ResolvedOptions& o, geometry_msgs::PoseStamped* out,
            std::string* why) {
  if (!to_ros_time(in.stamp_ns, o, &out->header.stamp, why)) return false;
  out->header.frame_id = o.raw.world_frame;
  pose_to_ros(in.position, in.orientation, o, &out->pose);
  return true;
}

bool from_ros(const geometry_msgs::PoseStamped& in, const ResolvedOptions& o, PoseData* out,
              std::string*) {
  out->stamp_ns = from_ros_time(in.header.stamp, o);
  pose_from_ros(in.pose, o, &out->position, &out->orientation);
  return true;
}

// ---------------------------------------------------------- Odometry

bool to_ros(const BaseStateData& in, const ResolvedOptions& o, nav_msgs::Odometry* out,
            std::string* why) {
  if (!to_ros_time(in.stamp_ns, o, &out->header.stamp, why)) return false;
  out->header.frame_id = o.raw.world_frame;
  out->child_frame_id = o.raw.base_frame;
  const Eigen::Matrix3d r = detail::euler_zyx_to_matrix(in.eta);
  pose_to_ros(in.p, detail::plain(Eigen::Quaterniond(r)), o, &out->pose.pose);
  // REP 105 / nav_msgs: the twist is in child_frame_id, i.e. the body.
  const Eigen::Matrix3d b = detail::body_matrix(o.body);
  put(detail::arr(b * (r.transpose() * detail::vec(in.v))), &out->twist.twist.linear);
  put(detail::map_vector(in.omega, b), &out->twist.twist.angular);
  out->pose.covariance.fill(0.0);
  out->twist.covariance.fill(0.0);
  return true;
}

bool from_ros(const nav_msgs::Odometry& in, const ResolvedOptions& o, BaseStateData* out,
              std::string* why) {
  Quat q;
  out->stamp_ns = from_ros_time(in.header.stamp, o);
  pose_from_ros(in.pose.pose, o, &out->p, &q);
  const Eigen::Quaterniond eq = detail::quat(q);
  if (!(eq.norm() > 0.5))
    return fail(why, "nav_msgs/Odometry (child '" + in.child_frame_id +
                         "'): orientation is not a unit quaternion");
  const Eigen::Matrix3d r = eq.normalized().toRotationMatrix();
  out->eta = detail::matrix_to_euler_zyx(r);
  const Eigen::Matrix3d bt = detail::body_matrix(o.body).transpose();
  out->v = detail::arr(r * (bt * detail::vec(get(in.twist.twist.linear))));
  out->omega = detail::map_vector(get(in.twist.twist.angular), bt);
  out->flags = 0;
  return true;
}

// -------------------------------------------------------------- Path

bool to_ros(const EePlanData& in, const ResolvedOptions& o, nav_msgs::Path* out, std::string* why) {
  if (!to_ros_time(in.stamp_ns, o, &out->header.stamp, why)) return false;
  out->header.frame_id = o.raw.world_frame;
  out->poses.resize(in.waypoints.size());
  for (std::size_t i = 0; i < in.waypoints.size(); ++i) {
    const EeWaypointData& w = in.waypoints[i];
    auto& ps = out->poses[i];
    if (!to_ros_time(w.t_ns, o, &ps.header.stamp, why)) {
      if (why) *why = "nav_msgs/Path: waypoint " + std::to_string(i) + ": " + *why;
      return false;
    }
    ps.header.frame_id = o.raw.world_frame;
    pose_to_ros(w.position, w.orientation, o, &ps.pose);
  }
  return true;
}

bool from_ros(const nav_msgs::Path& in, const ResolvedOptions& o, EePlanData* out, std::string*) {
  out->stamp_ns = from_ros_time(in.header.stamp, o);
  out->waypoints.resize(in.poses.size());
  for (std::size_t i = 0; i < in.poses.size(); ++i) {
    EeWaypointData& w = out->waypoints[i];
    w.t_ns = from_ros_time(in.poses[i].header.stamp, o);
    pose_from_ros(in.poses[i].pose, o, &w.position, &w.orientation);
    w.gripper_width = 0.0;  // nav_msgs/Path has no field for it
  }
  return true;
}

// ------------------------------------------------ whole-body command

bool to_ros(const WholeBodyCommandData& in, const ResolvedOptions& o,
            geometry_msgs::WrenchStamped* wrench, sensor_msgs::JointState* joints,
            std::string* why) {
  if (!to_ros_time(in.stamp_ns, o, &wrench->header.stamp, why)) return false;
  wrench->header.frame_id = o.raw.world_frame;
  put(detail::map_vector(in.f, detail::world_matrix(o.world)), &wrench->wrench.force);
  put(detail::map_vector(in.tau, detail::body_matrix(o.body)), &wrench->wrench.torque);
  joints->header.stamp = wrench->header.stamp;
  joints->header.frame_id.clear();
  if (!joint_names(in.q_ref.size(), o, &joints->name, "whole-body command's joint references", why))
    return false;
  joints->name.push_back(o.raw.gripper_joint_name);
  joints->position = in.q_ref;
  joints->position.push_back(in.gripper_width);
  joints->velocity.clear();
  joints->effort.clear();
  return true;
}

bool from_ros(const geometry_msgs::WrenchStamped& wrench, const sensor_msgs::JointState& joints,
              const ResolvedOptions& o, WholeBodyCommandData* out, std::string* why) {
  if (wrench.header.stamp != joints.header.stamp)
    return fail(why, "whole-body command: the WrenchStamped's stamp " +
                         std::to_string(wrench.header.stamp.toNSec()) +
                         " ns differs from the JointState's " +
                         std::to_string(joints.header.stamp.toNSec()) + " ns");
  if (joints.name.size() != joints.position.size())
    return fail(why, "whole-body command: JointState has " + std::to_string(joints.name.size()) +
                         " names but " + std::to_string(joints.position.size()) + " positions");
  out->stamp_ns = from_ros_time(wrench.header.stamp, o);
  out->f = detail::map_vector(get(wrench.wrench.force), detail::world_matrix(o.world).transpose());
  out->tau = detail::map_vector(get(wrench.wrench.torque), detail::body_matrix(o.body).transpose());
  out->q_ref = joints.position;
  out->gripper_width = 0.0;
  if (!joints.name.empty() && joints.name.back() == o.raw.gripper_joint_name) {
    out->gripper_width = joints.position.back();
    out->q_ref.pop_back();
  }
  return true;
}

// ----------------------------------------------------------------- tf

bool to_ros(const std::vector<TransformData>& in, const ResolvedOptions& o,
            tf2_msgs::TFMessage* out, std::string* why) {
  const Eigen::Matrix3d w = detail::world_matrix(o.world);
  const Eigen::Matrix3d b = detail::body_matrix(o.body);
  out->transforms.resize(in.size());
  for (std::size_t i = 0; i < in.size(); ++i) {
    const TransformData& t = in[i];
    auto& m = out->transforms[i];
    if (t.parent_frame.empty() || t.child_frame.empty() || t.parent_frame == t.child_frame)
      return fail(why, "tf2_msgs/TFMessage: transform " + std::to_string(i) + " ('" +
                           t.parent_frame + "' -> '" + t.child_frame +
                           "') needs two distinct, non-empty frames");
    if (!to_ros_time(t.stamp_ns, o, &m.header.stamp, why)) return false;
    m.header.frame_id = t.parent_frame;
    m.child_frame_id = t.child_frame;
    const Eigen::Matrix3d& cp = t.parent_frame == o.raw.world_frame ? w : b;
    const Eigen::Matrix3d& cc = t.child_frame == o.raw.world_frame ? w : b;
    put(detail::map_vector(t.translation, cp), &m.transform.translation);
    put(detail::map_rotation(t.rotation, cp, cc), &m.transform.rotation);
  }
  return true;
}

bool from_ros(const tf2_msgs::TFMessage& in, const ResolvedOptions& o,
              std::vector<TransformData>* out, std::string*) {
  const Eigen::Matrix3d wt = detail::world_matrix(o.world).transpose();
  const Eigen::Matrix3d bt = detail::body_matrix(o.body).transpose();
  out->resize(in.transforms.size());
  for (std::size_t i = 0; i < in.transforms.size(); ++i) {
    const auto& m = in.transforms[i];
    TransformData& t = (*out)[i];
    t.stamp_ns = from_ros_time(m.header.stamp, o);
    t.parent_frame = m.header.frame_id;
    t.child_frame = m.child_frame_id;
    const Eigen::Matrix3d& cp = t.parent_frame == o.raw.world_frame ? wt : bt;
    const Eigen::Matrix3d& cc = t.child_frame == o.raw.world_frame ? wt : bt;
    t.translation = detail::map_vector(get(m.transform.translation), cp);
    t.rotation = detail::map_rotation(get(m.transform.rotation), cp, cc);
  }
  return true;
}

bool base_transform(const BaseStateData& in, const ResolvedOptions& o, TransformData* out,
                    std::string* why) {
  if (in.stamp_ns + o.raw.epoch_ns < 0)
    return fail(why, "tf: stamp " + std::to_string(in.stamp_ns) + " ns is before ROS time 0");
  out->stamp_ns = in.stamp_ns;
  out->parent_frame = o.raw.world_frame;
  out->child_frame = o.raw.base_frame;
  out->translation = in.p;
  out->rotation = detail::plain(Eigen::Quaterniond(detail::euler_zyx_to_matrix(in.eta)));
  return true;
}

bool to_ros_clock(std::int64_t now_ns, const ResolvedOptions& o, rosgraph_msgs::Clock* out,
                  std::string* why) {
  return to_ros_time(now_ns, o, &out->clock, why);
}

}  // namespace amflow::ros_bridge
