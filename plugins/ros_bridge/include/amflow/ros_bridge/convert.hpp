#pragma once
/// @file
/// Converters between the plain mirrors of amflow's messages (types.hpp) and
/// ROS 1 messages. C++17 only: it includes ROS's generated headers, which do
/// not compile as C++20; C++20 code uses bag.hpp (or, later, the bridge's
/// publishers) instead.
///
/// Every function returns false and sets `*why` (if not null) to a message
/// naming the message type and the field when the input cannot be
/// converted (a negative stamp, a size that does not match, an encoding or
/// field type it does not read); the output is then unspecified. None throws.
/// Options are the ResolvedOptions of validate_options(), so everything that
/// can be rejected before the first message has been rejected there.
/// docs/ros.md has the mapping table.

#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/WrenchStamped.h>
#include <nav_msgs/Odometry.h>
#include <nav_msgs/Path.h>
#include <ros/time.h>
#include <rosgraph_msgs/Clock.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/JointState.h>
#include <sensor_msgs/PointCloud2.h>
#include <tf2_msgs/TFMessage.h>

#include <string>
#include <vector>

#include "amflow/ros_bridge/types.hpp"

namespace amflow::ros_bridge {

/// amflow stamp (ns) + options' epoch -> ros::Time; false if negative or past 2106.
bool to_ros_time(std::int64_t stamp_ns, const ResolvedOptions& o, ros::Time* out, std::string* why);
/// ros::Time -> amflow stamp (ns), the options' epoch subtracted.
std::int64_t from_ros_time(const ros::Time& t, const ResolvedOptions& o);

/// Imu -> sensor_msgs/Imu in options.imu_frame; orientation_covariance[0] = -1
/// (no orientation), the other covariances diagonal from the options.
bool to_ros(const ImuData& in, const ResolvedOptions& o, sensor_msgs::Imu* out, std::string* why);
bool from_ros(const sensor_msgs::Imu& in, const ResolvedOptions& o, ImuData* out, std::string* why);

/// PointCloud -> PointCloud2 (height 1, little endian, dense): x y z
/// intensity float32, the options' time field, `ring` uint16 from `line`.
bool to_ros(const CloudData& in, const ResolvedOptions& o, sensor_msgs::PointCloud2* out,
            std::string* why);
/// PointCloud2 -> PointCloud. Needs float32 or float64 x y z; reads
/// intensity (float32/64, uint8/16), `ring` or `line` (uint8/16) and the
/// first present of `t`, `offset_time` (uint32 ns), `timestamp` (float64,
/// absolute, unit from the options), `time` (float32/64 s). Without a time
/// field every offset is 0 and out->time_field is empty. Points with a
/// non-finite coordinate are dropped and counted. duration = largest offset.
bool from_ros(const sensor_msgs::PointCloud2& in, const ResolvedOptions& o, CloudData* out,
              std::string* why);

/// Image -> sensor_msgs/Image: rgb8 (3 channels) or mono8 (1), step = width * channels.
bool to_ros(const ImageData& in, const ResolvedOptions& o, sensor_msgs::Image* out,
            std::string* why);
/// sensor_msgs/Image (rgb8, bgr8 or mono8, any step >= the row) -> Image
/// (bgr8 is swapped to RGB).
bool from_ros(const sensor_msgs::Image& in, const ResolvedOptions& o, ImageData* out,
              std::string* why);

/// Image -> CompressedImage in the options' format (libjpeg / libpng; no
/// OpenCV). Format strings as image_transport writes them: "rgb8; jpeg
/// compressed bgr8" is what its plugin says; ours say "jpeg" / "png".
bool to_ros(const ImageData& in, const ResolvedOptions& o, sensor_msgs::CompressedImage* out,
            std::string* why);
/// CompressedImage (JPEG or PNG, told by the data's magic bytes) -> Image
/// (RGB, or mono for grayscale files).
bool from_ros(const sensor_msgs::CompressedImage& in, const ResolvedOptions& o, ImageData* out,
              std::string* why);

/// JointState -> sensor_msgs/JointState (name, position, velocity; effort
/// empty). The servo references are not a JointState field: to_ros_reference()
/// writes them as a JointState of their own (positions = references).
bool to_ros(const JointStateData& in, const ResolvedOptions& o, sensor_msgs::JointState* out,
            std::string* why);
bool to_ros_reference(const JointStateData& in, const ResolvedOptions& o,
                      sensor_msgs::JointState* out, std::string* why);
/// sensor_msgs/JointState -> JointState (position, velocity; reference empty).
/// Joint names are not checked against the options (another driver's names
/// are its own); an empty velocity stays empty.
bool from_ros(const sensor_msgs::JointState& in, const ResolvedOptions& o, JointStateData* out,
              std::string* why);

/// Pose -> PoseStamped in world_frame (the pose of a child in world).
bool to_ros(const PoseData& in, const ResolvedOptions& o, geometry_msgs::PoseStamped* out,
            std::string* why);
bool from_ros(const geometry_msgs::PoseStamped& in, const ResolvedOptions& o, PoseData* out,
              std::string* why);

/// BaseState -> Odometry: frame_id world_frame, child_frame_id base_frame;
/// pose = (p, R(eta)); twist in the child (body) frame: linear R^T v,
/// angular omega. Covariances zero (unknown); flags are not carried.
bool to_ros(const BaseStateData& in, const ResolvedOptions& o, nav_msgs::Odometry* out,
            std::string* why);
/// Odometry -> BaseState: v = R twist.linear, eta = ZYX Euler of the
/// orientation, omega = twist.angular; flags 0.
bool from_ros(const nav_msgs::Odometry& in, const ResolvedOptions& o, BaseStateData* out,
              std::string* why);

/// EePlan -> Path in world_frame: header.stamp = the plan's stamp, one
/// PoseStamped per waypoint stamped with its time. gripper_width has no field
/// in nav_msgs/Path and is not carried.
bool to_ros(const EePlanData& in, const ResolvedOptions& o, nav_msgs::Path* out, std::string* why);
bool from_ros(const nav_msgs::Path& in, const ResolvedOptions& o, EePlanData* out,
              std::string* why);

/// WholeBodyCommand -> WrenchStamped (force = f, world; torque = tau, body;
/// frame_id = world_frame) plus JointState (joint_names + gripper_joint_name,
/// position = q_ref + gripper_width), both with the command's stamp.
bool to_ros(const WholeBodyCommandData& in, const ResolvedOptions& o,
            geometry_msgs::WrenchStamped* wrench, sensor_msgs::JointState* joints,
            std::string* why);
/// The inverse; the two stamps must be equal; the last joint whose name is
/// gripper_joint_name (if any) is the gripper width.
bool from_ros(const geometry_msgs::WrenchStamped& wrench, const sensor_msgs::JointState& joints,
              const ResolvedOptions& o, WholeBodyCommandData* out, std::string* why);

/// Transforms -> tf2_msgs/TFMessage, frames as the caller names them. The
/// conventions apply per frame: a frame named world_frame is a world frame,
/// any other a body frame, so translation' = C_parent t and
/// R' = C_parent R C_child^T (identity with the default conventions).
bool to_ros(const std::vector<TransformData>& in, const ResolvedOptions& o,
            tf2_msgs::TFMessage* out, std::string* why);
bool from_ros(const tf2_msgs::TFMessage& in, const ResolvedOptions& o,
              std::vector<TransformData>* out, std::string* why);
/// The base's transform world_frame -> base_frame of a BaseState, in
/// amflow's frames (to_ros() of it applies the conventions): what rviz needs
/// to draw the vehicle.
bool base_transform(const BaseStateData& in, const ResolvedOptions& o, TransformData* out,
                    std::string* why);

/// rosgraph_msgs/Clock of an amflow time (for /clock in sim mode).
bool to_ros_clock(std::int64_t now_ns, const ResolvedOptions& o, rosgraph_msgs::Clock* out,
                  std::string* why);

}  // namespace amflow::ros_bridge
