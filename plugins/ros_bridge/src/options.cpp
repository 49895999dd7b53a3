// validate_options(): everything a converter cannot honour is rejected here,
// before the first message, with the option's name and the accepted values.

#include <stdexcept>
#include <string>
#include <utility>

#include "amflow/ros_bridge/types.hpp"

namespace amflow::ros_bridge {
namespace {

bool fail(std::string* why, const std::string& text) {
  if (why) *why = "ConvertOptions." + text;
  return false;
}

// tf2 refuses frame ids with a leading '/' and ids with whitespace confuse
// every tool; empty ids make rviz drop the message.
bool check_frame(const char* name, const std::string& id, std::string* why) {
  if (id.empty()) return fail(why, std::string(name) + ": empty frame id");
  if (id.front() == '/')
    return fail(why, std::string(name) + ": '" + id +
                         "' starts with '/', which tf2 refuses (write '" + id.substr(1) + "')");
  if (id.find_first_of(" \t\n") != std::string::npos)
    return fail(why, std::string(name) + ": '" + id + "' contains whitespace");
  return true;
}

}  // namespace

bool validate_options(const ConvertOptions& o, ResolvedOptions* out, std::string* why) {
  ResolvedOptions r;
  r.raw = o;
  if (o.world_convention == "enu")
    r.world = WorldConvention::kEnu;
  else if (o.world_convention == "ned")
    r.world = WorldConvention::kNed;
  else
    return fail(why, "world_convention: '" + o.world_convention +
                         "' is not one of: enu (REP 103, default), ned");
  if (o.body_convention == "flu")
    r.body = BodyConvention::kFlu;
  else if (o.body_convention == "frd")
    r.body = BodyConvention::kFrd;
  else
    return fail(why, "body_convention: '" + o.body_convention +
                         "' is not one of: flu (REP 103, default), frd");

  const std::pair<const char*, const std::string*> frames[] = {
      {"world_frame", &o.world_frame},   {"base_frame", &o.base_frame},
      {"imu_frame", &o.imu_frame},       {"lidar_frame", &o.lidar_frame},
      {"camera_frame", &o.camera_frame}, {"ee_frame", &o.ee_frame}};
  for (const auto& [name, id] : frames)
    if (!check_frame(name, *id, why)) return false;
  if (o.world_frame == o.base_frame)
    return fail(why, "base_frame: '" + o.base_frame + "' is also the world_frame");

  for (std::size_t i = 0; i < o.joint_names.size(); ++i) {
    if (o.joint_names[i].empty())
      return fail(why, "joint_names[" + std::to_string(i) + "]: empty name");
    for (std::size_t j = 0; j < i; ++j)
      if (o.joint_names[i] == o.joint_names[j])
        return fail(why, "joint_names[" + std::to_string(i) + "]: '" + o.joint_names[i] +
                             "' repeats joint_names[" + std::to_string(j) + "]");
    if (o.joint_names[i] == o.gripper_joint_name)
      return fail(why, "joint_names[" + std::to_string(i) + "]: '" + o.joint_names[i] +
                           "' is also the gripper_joint_name");
  }
  if (o.gripper_joint_name.empty()) return fail(why, "gripper_joint_name: empty name");

  if (o.cloud_time_field == "t")
    r.cloud_time = CloudTimeField::kOusterT;
  else if (o.cloud_time_field == "offset_time")
    r.cloud_time = CloudTimeField::kLivoxOffsetTime;
  else if (o.cloud_time_field == "timestamp")
    r.cloud_time = CloudTimeField::kLivoxTimestamp;
  else if (o.cloud_time_field == "time")
    r.cloud_time = CloudTimeField::kVelodyneTime;
  else
    return fail(why, "cloud_time_field: '" + o.cloud_time_field +
                         "' is not one of: t (uint32 ns, Ouster; default), offset_time (uint32 "
                         "ns, Livox), timestamp (float64 absolute ns, livox_ros_driver2), time "
                         "(float32 s, Velodyne)");
  if (o.cloud_timestamp_unit == "ns")
    r.timestamp_in_seconds = false;
  else if (o.cloud_timestamp_unit == "s")
    r.timestamp_in_seconds = true;
  else
    return fail(why, "cloud_timestamp_unit: '" + o.cloud_timestamp_unit +
                         "' is not one of: ns (Livox, default), s (Hesai)");

  if (o.image_encoding != "rgb8")
    return fail(why, "image_encoding: '" + o.image_encoding +
                         "' cannot be written: amflow images are RGB8 or MONO8, written as rgb8 "
                         "or mono8 (reading accepts rgb8, bgr8, mono8)");
  if (o.compressed_format == "jpeg")
    r.compressed_png = false;
  else if (o.compressed_format == "png")
    r.compressed_png = true;
  else
    return fail(why, "compressed_format: '" + o.compressed_format + "' is not one of: jpeg, png");
  if (o.jpeg_quality < 1 || o.jpeg_quality > 100)
    return fail(why, "jpeg_quality: " + std::to_string(o.jpeg_quality) + " is not in 1..100");

  if (!(o.imu_gyro_variance >= 0.0))
    return fail(why, "imu_gyro_variance: must be >= 0 (0 = unknown), got " +
                         std::to_string(o.imu_gyro_variance));
  if (!(o.imu_accel_variance >= 0.0))
    return fail(why, "imu_accel_variance: must be >= 0 (0 = unknown), got " +
                         std::to_string(o.imu_accel_variance));
  if (o.epoch_ns < 0) return fail(why, "epoch_ns: " + std::to_string(o.epoch_ns) + " is negative");

  if (out) *out = std::move(r);
  return true;
}

ResolvedOptions resolve_options(const ConvertOptions& options) {
  ResolvedOptions r;
  std::string why;
  if (!validate_options(options, &r, &why)) throw std::invalid_argument(why);
  return r;
}

}  // namespace amflow::ros_bridge
