#pragma once
/// @file
/// Plain mirrors of amflow's standard messages and the options of their ROS 1
/// conversion, in C++17 with no ROS and no amflow SDK include.
///
/// Why mirrors: ROS 1's generated message headers do not compile as C++20
/// (they use `std::allocator<void>::rebind`) and the amflow SDK needs C++20
/// (concepts, `operator<=>`). The converter library is C++17 and speaks these
/// structs; amflow_adapter.hpp (C++20) maps amflow::msgs onto them. Each
/// struct mirrors the amflow message of the same name field by field (same
/// names, units and frames); stamps are amflow::Time's nanoseconds.
///
/// Each mirror's fields are listed once, by `fields(m, f)` below it: it calls
/// `f("name", m.member)` for every member that mirrors the amflow message, in
/// the message's order and with the names of its fields() (the SDK's, in
/// amflow/msgs/). The record stream to the bag writer (wire.hpp) is derived
/// from these lists, and a test checks them against the SDK's. A list takes
/// the struct const (reading) or not (writing).

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <type_traits>
#include <vector>

namespace amflow::ros_bridge {

/// Enables a field list `fields(M& m, F&& f)` for M = T and M = const T.
template <class M, class T>
using if_mirror = std::enable_if_t<std::is_same_v<std::remove_const_t<M>, T>>;

/// A 3-vector (x, y, z).
using Vec3 = std::array<double, 3>;

/// A unit quaternion, Hamilton convention, scalar first.
struct Quat {
  double w = 1.0, x = 0.0, y = 0.0, z = 0.0;
};

/// Mirror of amflow::msgs::Imu: body frame, rad/s and m/s^2 (specific force).
struct ImuData {
  std::int64_t stamp_ns = 0;
  Vec3 angular_velocity{};
  Vec3 linear_acceleration{};
};
template <class M, class F>
constexpr if_mirror<M, ImuData> fields(M& m, F&& f) {
  f("stamp", m.stamp_ns);
  f("angular_velocity", m.angular_velocity);
  f("linear_acceleration", m.linear_acceleration);
}

/// Mirror of amflow::msgs::Point (same members, same layout).
struct CloudPoint {
  float x = 0, y = 0, z = 0;  ///< m, sensor frame
  float intensity = 0;        ///< sensor units
  float time_offset = 0;      ///< s after the cloud's stamp
  std::uint8_t line = 0;      ///< laser line / ring
};
template <class M, class F>
constexpr if_mirror<M, CloudPoint> fields(M& m, F&& f) {
  f("x", m.x);
  f("y", m.y);
  f("z", m.z);
  f("intensity", m.intensity);
  f("time_offset", m.time_offset);
  f("line", m.line);
}

/// Mirror of amflow::msgs::PointCloud.
struct CloudData {
  std::int64_t stamp_ns = 0;  ///< time of the first point
  double duration = 0.0;      ///< s covered by the scan
  std::vector<CloudPoint> points;
  /// Set when read from ROS: the name of the per-point time field the
  /// offsets came from, or empty when the cloud had none (then every
  /// time_offset is 0 and undistortion is not possible). Not used on writing.
  std::string time_field;
  /// Set when read from ROS: points dropped because x, y or z was not finite
  /// (organised clouds mark missing returns with NaN).
  std::size_t dropped_points = 0;
};
/// time_field and dropped_points are not the amflow message's: not listed.
template <class M, class F>
constexpr if_mirror<M, CloudData> fields(M& m, F&& f) {
  f("stamp", m.stamp_ns);
  f("duration", m.duration);
  f("points", m.points);
}

/// Mirror of amflow::msgs::Image: row-major, top row first, interleaved.
struct ImageData {
  std::int64_t stamp_ns = 0;
  int width = 0;
  int height = 0;
  int channels = 3;                ///< 3 = RGB8, 1 = MONO8
  std::vector<std::uint8_t> data;  ///< height * width * channels bytes
};
template <class M, class F>
constexpr if_mirror<M, ImageData> fields(M& m, F&& f) {
  f("stamp", m.stamp_ns);
  f("width", m.width);
  f("height", m.height);
  f("channels", m.channels);
  f("data", m.data);
}

/// Mirror of amflow::msgs::JointState.
struct JointStateData {
  std::int64_t stamp_ns = 0;
  std::vector<double> position;   ///< rad or m
  std::vector<double> velocity;   ///< rad/s or m/s; empty if not measured
  std::vector<double> reference;  ///< servo goal positions; empty if not reported
};
template <class M, class F>
constexpr if_mirror<M, JointStateData> fields(M& m, F&& f) {
  f("stamp", m.stamp_ns);
  f("position", m.position);
  f("velocity", m.velocity);
  f("reference", m.reference);
}

/// Mirror of amflow::msgs::Pose: child frame in parent frame.
struct PoseData {
  std::int64_t stamp_ns = 0;
  Vec3 position{};
  Quat orientation{};  ///< parent_R_child
};
template <class M, class F>
constexpr if_mirror<M, PoseData> fields(M& m, F&& f) {
  f("stamp", m.stamp_ns);
  f("position", m.position);
  f("orientation", m.orientation);
}

/// Mirror of amflow::msgs::BaseState (x = [p, v, eta, omega]).
struct BaseStateData {
  std::int64_t stamp_ns = 0;
  Vec3 p{};      ///< position in world, m
  Vec3 v{};      ///< velocity in world, m/s
  Vec3 eta{};    ///< roll, pitch, yaw (ZYX: R = Rz(yaw) Ry(pitch) Rx(roll)), rad
  Vec3 omega{};  ///< angular velocity in body, rad/s
  std::uint32_t flags = 0;
};
template <class M, class F>
constexpr if_mirror<M, BaseStateData> fields(M& m, F&& f) {
  f("stamp", m.stamp_ns);
  f("p", m.p);
  f("v", m.v);
  f("eta", m.eta);
  f("omega", m.omega);
  f("flags", m.flags);
}

/// Mirror of amflow::msgs::EeWaypoint.
struct EeWaypointData {
  std::int64_t t_ns = 0;
  Vec3 position{};     ///< EE in world, m
  Quat orientation{};  ///< world_R_ee
  double gripper_width = 0.0;
};
template <class M, class F>
constexpr if_mirror<M, EeWaypointData> fields(M& m, F&& f) {
  f("t", m.t_ns);
  f("position", m.position);
  f("orientation", m.orientation);
  f("gripper_width", m.gripper_width);
}

/// Mirror of amflow::msgs::EePlan.
struct EePlanData {
  std::int64_t stamp_ns = 0;
  std::vector<EeWaypointData> waypoints;
};
template <class M, class F>
constexpr if_mirror<M, EePlanData> fields(M& m, F&& f) {
  f("stamp", m.stamp_ns);
  f("waypoints", m.waypoints);
}

/// Mirror of amflow::msgs::WholeBodyCommand (u = [f, tau, q_ref]).
struct WholeBodyCommandData {
  std::int64_t stamp_ns = 0;
  Vec3 f{};    ///< force in world, N, gravity excluded
  Vec3 tau{};  ///< torque in body, N m
  std::vector<double> q_ref;
  double gripper_width = 0.0;
};
template <class M, class F>
constexpr if_mirror<M, WholeBodyCommandData> fields(M& m, F&& f) {
  f("stamp", m.stamp_ns);
  f("f", m.f);
  f("tau", m.tau);
  f("q_ref", m.q_ref);
  f("gripper_width", m.gripper_width);
}

/// One tf transform: child frame's pose in the parent frame.
struct TransformData {
  std::int64_t stamp_ns = 0;
  std::string parent_frame;
  std::string child_frame;
  Vec3 translation{};
  Quat rotation{};  ///< parent_R_child
};
/// (No amflow message: a record of the bag stream, wire.hpp.)
template <class M, class F>
constexpr if_mirror<M, TransformData> fields(M& m, F&& f) {
  f("stamp", m.stamp_ns);
  f("parent_frame", m.parent_frame);
  f("child_frame", m.child_frame);
  f("translation", m.translation);
  f("rotation", m.rotation);
}

/// How amflow's world and body frames are written in ROS.
///
/// amflow's world is ENU (x east, y north, z up) and its body frames are FLU
/// (x forward, y left, z up), which is what REP 103 asks of ROS, so the
/// defaults convert nothing and rviz shows the vehicle upright. `ned` / `frd`
/// are for stacks that use aerospace frames (PX4's): vectors and rotations
/// are then mapped with the axis permutations ENU->NED (x,y,z)->(y,x,-z) and
/// FLU->FRD (x,y,z)->(x,-y,-z), both ways.
enum class WorldConvention { kEnu, kNed };
enum class BodyConvention { kFlu, kFrd };

/// Which per-point time field PointCloud2 writes.
///  - kOusterT:         `t`, uint32, ns after the stamp (Ouster's driver)
///  - kLivoxOffsetTime: `offset_time`, uint32, ns after the stamp (Livox CustomPoint)
///  - kLivoxTimestamp:  `timestamp`, float64, absolute ns (livox_ros_driver2's PointCloud2)
///  - kVelodyneTime:    `time`, float32, s after the stamp (velodyne_pointcloud)
enum class CloudTimeField { kOusterT, kLivoxOffsetTime, kLivoxTimestamp, kVelodyneTime };

/// Options of every conversion, validated once by validate_options().
/// Frame ids follow REP 105's names.
struct ConvertOptions {
  std::string world_convention = "enu";  ///< "enu" (default) or "ned"
  std::string body_convention = "flu";   ///< "flu" (default) or "frd"

  std::string world_frame = "map";       ///< frame_id of world-frame data
  std::string base_frame = "base_link";  ///< child_frame_id of the base
  std::string imu_frame = "imu_link";
  std::string lidar_frame = "lidar_link";
  std::string camera_frame = "camera_link";
  std::string ee_frame = "ee_link";  ///< child frame of end-effector poses

  /// Joint names written in JointState messages. Empty: "joint0", "joint1"...
  std::vector<std::string> joint_names;
  /// Name of the gripper's entry in the whole-body command's joint references.
  std::string gripper_joint_name = "gripper";

  /// The per-point time field PointCloud2 writes: "t" (default, Ouster),
  /// "offset_time" (Livox), "timestamp" (livox_ros_driver2) or "time"
  /// (Velodyne). Reading accepts any of them whatever this says.
  std::string cloud_time_field = "t";
  /// Unit of a float64 `timestamp` field when reading: "ns" (Livox's driver,
  /// default) or "s" (Hesai's). Absolute time in both.
  std::string cloud_timestamp_unit = "ns";

  /// Encoding of written images: only "rgb8" (3-channel images; 1-channel
  /// images are written as "mono8"). Reading accepts rgb8, bgr8 and mono8.
  std::string image_encoding = "rgb8";
  /// CompressedImage format written: "jpeg" or "png".
  std::string compressed_format = "jpeg";
  int jpeg_quality = 90;  ///< 1..100

  /// Diagonal variances written in sensor_msgs/Imu, (rad/s)^2 and (m/s^2)^2;
  /// 0 means unknown (REP 145). Orientation is not estimated: its covariance
  /// element 0 is -1.
  double imu_gyro_variance = 0.0;
  double imu_accel_variance = 0.0;

  /// ROS time of amflow's t = 0, ns. Sim time starts at 0: 0 keeps ROS stamps
  /// equal to amflow's; a live bridge on the wall clock sets the epoch of its
  /// run's start. A stamp that would be negative in ROS is an error.
  std::int64_t epoch_ns = 0;
};

/// Options after validation: the strings resolved to enums.
struct ResolvedOptions {
  ConvertOptions raw;
  WorldConvention world = WorldConvention::kEnu;
  BodyConvention body = BodyConvention::kFlu;
  CloudTimeField cloud_time = CloudTimeField::kOusterT;
  bool timestamp_in_seconds = false;
  bool compressed_png = false;
};

/// Checks every option and resolves it. Returns false and sets `*why` to a
/// located message ("ConvertOptions.cloud_time_field: 'x' is not one of ...")
/// when an option cannot be honoured; `why` may be null.
bool validate_options(const ConvertOptions& options, ResolvedOptions* out, std::string* why);

/// validate_options() that throws std::invalid_argument with the message.
ResolvedOptions resolve_options(const ConvertOptions& options);

}  // namespace amflow::ros_bridge
