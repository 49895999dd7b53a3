// Stamps, sensor_msgs/Imu, sensor_msgs/PointCloud2 and sensor_msgs/Image.

#include <sensor_msgs/image_encodings.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include "amflow/ros_bridge/convert.hpp"
#include "frames.hpp"

namespace amflow::ros_bridge {
namespace {

bool fail(std::string* why, const std::string& text) {
  if (why) *why = text;
  return false;
}

void imu_vec(const Vec3& v, geometry_msgs::Vector3* out) {
  out->x = v[0];
  out->y = v[1];
  out->z = v[2];
}
Vec3 imu_vec(const geometry_msgs::Vector3& v) { return {v.x, v.y, v.z}; }

// PointCloud2 field access: the value of one field of one point as a double,
// whatever its datatype.
double field_value(const std::uint8_t* p, std::uint8_t datatype) {
  switch (datatype) {
    case sensor_msgs::PointField::INT8: {
      std::int8_t v;
      std::memcpy(&v, p, 1);
      return v;
    }
    case sensor_msgs::PointField::UINT8:
      return *p;
    case sensor_msgs::PointField::INT16: {
      std::int16_t v;
      std::memcpy(&v, p, 2);
      return v;
    }
    case sensor_msgs::PointField::UINT16: {
      std::uint16_t v;
      std::memcpy(&v, p, 2);
      return v;
    }
    case sensor_msgs::PointField::INT32: {
      std::int32_t v;
      std::memcpy(&v, p, 4);
      return v;
    }
    case sensor_msgs::PointField::UINT32: {
      std::uint32_t v;
      std::memcpy(&v, p, 4);
      return v;
    }
    case sensor_msgs::PointField::FLOAT32: {
      float v;
      std::memcpy(&v, p, 4);
      return v;
    }
    default: {
      double v;
      std::memcpy(&v, p, 8);
      return v;
    }
  }
}

std::size_t datatype_size(std::uint8_t datatype) {
  switch (datatype) {
    case sensor_msgs::PointField::INT8:
    case sensor_msgs::PointField::UINT8:
      return 1;
    case sensor_msgs::PointField::INT16:
    case sensor_msgs::PointField::UINT16:
      return 2;
    case sensor_msgs::PointField::INT32:
    case sensor_msgs::PointField::UINT32:
    case sensor_msgs::PointField::FLOAT32:
      return 4;
    case sensor_msgs::PointField::FLOAT64:
      return 8;
    default:
      return 0;
  }
}

const char* datatype_name(std::uint8_t datatype) {
  static const char* const names[] = {"?",     "int8",   "uint8",   "int16",  "uint16",
                                      "int32", "uint32", "float32", "float64"};
  return datatype <= 8 ? names[datatype] : "?";
}

sensor_msgs::PointField make_field(const char* name, std::uint32_t offset, std::uint8_t type) {
  sensor_msgs::PointField f;
  f.name = name;
  f.offset = offset;
  f.datatype = type;
  f.count = 1;
  return f;
}

template <class T>
void put(std::uint8_t* p, T v) {
  std::memcpy(p, &v, sizeof v);
}

}  // namespace

bool to_ros_time(std::int64_t stamp_ns, const ResolvedOptions& o, ros::Time* out,
                 std::string* why) {
  if (stamp_ns > std::numeric_limits<std::int64_t>::max() - o.raw.epoch_ns)
    return fail(why, "stamp " + std::to_string(stamp_ns) + " ns overflows with epoch_ns");
  const std::int64_t t = stamp_ns + o.raw.epoch_ns;
  if (t < 0)
    return fail(why, "stamp " + std::to_string(stamp_ns) + " ns is before ROS time 0 (epoch_ns " +
                         std::to_string(o.raw.epoch_ns) + ")");
  const std::int64_t sec = t / 1000000000;
  if (sec > std::numeric_limits<std::uint32_t>::max())
    return fail(why, "stamp " + std::to_string(stamp_ns) + " ns is past ROS time's range (2106)");
  *out = ros::Time(static_cast<std::uint32_t>(sec), static_cast<std::uint32_t>(t % 1000000000));
  return true;
}

std::int64_t from_ros_time(const ros::Time& t, const ResolvedOptions& o) {
  return static_cast<std::int64_t>(t.sec) * 1000000000 + t.nsec - o.raw.epoch_ns;
}

// ------------------------------------------------------------------- Imu

bool to_ros(const ImuData& in, const ResolvedOptions& o, sensor_msgs::Imu* out, std::string* why) {
  if (!to_ros_time(in.stamp_ns, o, &out->header.stamp, why)) return false;
  out->header.frame_id = o.raw.imu_frame;
  const Eigen::Matrix3d b = detail::body_matrix(o.body);
  out->orientation = geometry_msgs::Quaternion();
  out->orientation.w = 1.0;
  out->orientation_covariance.fill(0.0);
  out->orientation_covariance[0] = -1.0;  // REP 145: no orientation estimate
  imu_vec(detail::map_vector(in.angular_velocity, b), &out->angular_velocity);
  imu_vec(detail::map_vector(in.linear_acceleration, b), &out->linear_acceleration);
  out->angular_velocity_covariance.fill(0.0);
  out->linear_acceleration_covariance.fill(0.0);
  for (int i = 0; i < 3; ++i) {
    out->angular_velocity_covariance[4 * i] = o.raw.imu_gyro_variance;
    out->linear_acceleration_covariance[4 * i] = o.raw.imu_accel_variance;
  }
  return true;
}

bool from_ros(const sensor_msgs::Imu& in, const ResolvedOptions& o, ImuData* out, std::string*) {
  out->stamp_ns = from_ros_time(in.header.stamp, o);
  const Eigen::Matrix3d bt = detail::body_matrix(o.body).transpose();
  out->angular_velocity = detail::map_vector(imu_vec(in.angular_velocity), bt);
  out->linear_acceleration = detail::map_vector(imu_vec(in.linear_acceleration), bt);
  return true;
}

// ------------------------------------------------------------ PointCloud2

bool to_ros(const CloudData& in, const ResolvedOptions& o, sensor_msgs::PointCloud2* out,
            std::string* why) {
  if (!to_ros_time(in.stamp_ns, o, &out->header.stamp, why)) return false;
  out->header.frame_id = o.raw.lidar_frame;
  using PF = sensor_msgs::PointField;
  const char* time_name = "t";
  std::uint8_t time_type = PF::UINT32;
  switch (o.cloud_time) {
    case CloudTimeField::kOusterT:
      break;
    case CloudTimeField::kLivoxOffsetTime:
      time_name = "offset_time";
      break;
    case CloudTimeField::kLivoxTimestamp:
      time_name = "timestamp";
      time_type = PF::FLOAT64;
      break;
    case CloudTimeField::kVelodyneTime:
      time_name = "time";
      time_type = PF::FLOAT32;
      break;
  }
  const std::uint32_t time_size = static_cast<std::uint32_t>(datatype_size(time_type));
  const std::uint32_t ring_offset = 16 + time_size;
  const std::uint32_t align = time_size == 8 ? 8 : 4;
  const std::uint32_t step = (ring_offset + 2 + align - 1) / align * align;
  out->fields = {make_field("x", 0, PF::FLOAT32),      make_field("y", 4, PF::FLOAT32),
                 make_field("z", 8, PF::FLOAT32),      make_field("intensity", 12, PF::FLOAT32),
                 make_field(time_name, 16, time_type), make_field("ring", ring_offset, PF::UINT16)};
  if (in.points.size() > std::numeric_limits<std::uint32_t>::max() / step)
    return fail(why, "sensor_msgs/PointCloud2: " + std::to_string(in.points.size()) +
                         " points do not fit one message");
  out->height = 1;
  out->width = static_cast<std::uint32_t>(in.points.size());
  out->is_bigendian = false;
  out->point_step = step;
  out->row_step = step * out->width;
  out->is_dense = true;
  out->data.assign(static_cast<std::size_t>(out->row_step), 0);
  const bool flip = o.body == BodyConvention::kFrd;
  const double stamp_abs_ns = static_cast<double>(in.stamp_ns + o.raw.epoch_ns);
  for (std::size_t i = 0; i < in.points.size(); ++i) {
    const CloudPoint& p = in.points[i];
    std::uint8_t* d = out->data.data() + i * step;
    put(d + 0, p.x);
    put(d + 4, flip ? -p.y : p.y);
    put(d + 8, flip ? -p.z : p.z);
    put(d + 12, p.intensity);
    if (!(p.time_offset >= 0.0f))
      return fail(why, "sensor_msgs/PointCloud2: point " + std::to_string(i) + " has time_offset " +
                           std::to_string(p.time_offset) + " s (must be >= 0)");
    if (time_type == PF::UINT32) {
      const double ns = std::round(static_cast<double>(p.time_offset) * 1e9);
      if (ns > std::numeric_limits<std::uint32_t>::max())
        return fail(why, std::string("sensor_msgs/PointCloud2: point ") + std::to_string(i) +
                             " has time_offset " + std::to_string(p.time_offset) +
                             " s, past what a uint32 '" + time_name + "' in ns holds (4.29 s)");
      put(d + 16, static_cast<std::uint32_t>(ns));
    } else if (time_type == PF::FLOAT64) {
      const double ns = stamp_abs_ns + std::round(static_cast<double>(p.time_offset) * 1e9);
      put(d + 16, o.timestamp_in_seconds ? ns * 1e-9 : ns);
    } else {
      put(d + 16, p.time_offset);
    }
    put(d + ring_offset, static_cast<std::uint16_t>(p.line));
  }
  return true;
}

bool from_ros(const sensor_msgs::PointCloud2& in, const ResolvedOptions& o, CloudData* out,
              std::string* why) {
  const std::string where = "sensor_msgs/PointCloud2 (frame '" + in.header.frame_id + "'): ";
  if (in.is_bigendian) return fail(why, where + "big-endian data is not read");
  const sensor_msgs::PointField* fx = nullptr;
  const sensor_msgs::PointField* fy = nullptr;
  const sensor_msgs::PointField* fz = nullptr;
  const sensor_msgs::PointField* fi = nullptr;
  const sensor_msgs::PointField* fring = nullptr;
  const sensor_msgs::PointField* ftime = nullptr;
  int time_rank = 99;
  static const char* const kTimeNames[] = {"t", "offset_time", "timestamp", "time"};
  for (const auto& f : in.fields) {
    const std::size_t size = datatype_size(f.datatype);
    if (size == 0)
      return fail(
          why, where + "field '" + f.name + "' has unknown datatype " + std::to_string(f.datatype));
    if (static_cast<std::size_t>(f.offset) + size > in.point_step)
      return fail(why, where + "field '" + f.name + "' at offset " + std::to_string(f.offset) +
                           " runs past point_step " + std::to_string(in.point_step));
    if (f.name == "x") fx = &f;
    if (f.name == "y") fy = &f;
    if (f.name == "z") fz = &f;
    if (f.name == "intensity") fi = &f;
    if (f.name == "ring" || (f.name == "line" && !fring)) fring = &f;
    for (int r = 0; r < 4; ++r)
      if (f.name == kTimeNames[r] && r < time_rank) {
        time_rank = r;
        ftime = &f;
      }
  }
  using PF = sensor_msgs::PointField;
  for (const auto* f : {fx, fy, fz})
    if (f && f->datatype != PF::FLOAT32 && f->datatype != PF::FLOAT64)
      return fail(why, where + "field '" + f->name + "' is " + datatype_name(f->datatype) +
                           ", expected float32 or float64");
  if (!fx || !fy || !fz) return fail(why, where + "has no x, y and z fields");
  if (ftime) {
    const bool ok =
        (time_rank <= 1 && ftime->datatype == PF::UINT32) ||
        (time_rank == 2 && ftime->datatype == PF::FLOAT64) ||
        (time_rank == 3 && (ftime->datatype == PF::FLOAT32 || ftime->datatype == PF::FLOAT64));
    if (!ok)
      return fail(why, where + "time field '" + ftime->name + "' is " +
                           datatype_name(ftime->datatype) + ", expected " +
                           (time_rank <= 1   ? "uint32 (ns after the stamp)"
                            : time_rank == 2 ? "float64 (absolute time)"
                                             : "float32 or float64 (s after the stamp)"));
  }
  const std::size_t n = static_cast<std::size_t>(in.width) * in.height;
  if (in.point_step == 0 && n > 0) return fail(why, where + "point_step is 0");
  if (in.row_step < static_cast<std::uint64_t>(in.width) * in.point_step)
    return fail(why, where + "row_step " + std::to_string(in.row_step) + " < width * point_step");
  if (in.data.size() < static_cast<std::size_t>(in.row_step) * in.height)
    return fail(why, where + "data holds " + std::to_string(in.data.size()) + " bytes, " +
                         std::to_string(static_cast<std::size_t>(in.row_step) * in.height) +
                         " expected (row_step * height)");

  out->stamp_ns = from_ros_time(in.header.stamp, o);
  out->time_field = ftime ? ftime->name : "";
  out->points.clear();
  out->points.reserve(n);
  out->dropped_points = 0;
  out->duration = 0.0;
  const bool flip = o.body == BodyConvention::kFrd;
  const double stamp_abs_ns =
      static_cast<double>(in.header.stamp.sec) * 1e9 + static_cast<double>(in.header.stamp.nsec);
  for (std::uint32_t row = 0; row < in.height; ++row) {
    for (std::uint32_t col = 0; col < in.width; ++col) {
      const std::uint8_t* d =
          in.data.data() + static_cast<std::size_t>(row) * in.row_step + col * in.point_step;
      CloudPoint p;
      const double x = field_value(d + fx->offset, fx->datatype);
      const double y = field_value(d + fy->offset, fy->datatype);
      const double z = field_value(d + fz->offset, fz->datatype);
      if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) {
        ++out->dropped_points;
        continue;
      }
      p.x = static_cast<float>(x);
      p.y = static_cast<float>(flip ? -y : y);
      p.z = static_cast<float>(flip ? -z : z);
      if (fi) p.intensity = static_cast<float>(field_value(d + fi->offset, fi->datatype));
      if (fring)
        p.line = static_cast<std::uint8_t>(field_value(d + fring->offset, fring->datatype));
      if (ftime) {
        const double v = field_value(d + ftime->offset, ftime->datatype);
        double offset_s = 0.0;
        if (time_rank <= 1)
          offset_s = v * 1e-9;
        else if (time_rank == 2)
          offset_s = o.timestamp_in_seconds ? (v - stamp_abs_ns * 1e-9) : (v - stamp_abs_ns) * 1e-9;
        else
          offset_s = v;
        p.time_offset = static_cast<float>(offset_s);
        // amflow's duration is the last offset as stored (float).
        if (p.time_offset > out->duration) out->duration = p.time_offset;
      }
      out->points.push_back(p);
    }
  }
  return true;
}

// ------------------------------------------------------------------ Image

bool to_ros(const ImageData& in, const ResolvedOptions& o, sensor_msgs::Image* out,
            std::string* why) {
  if (in.channels != 1 && in.channels != 3)
    return fail(why, "sensor_msgs/Image: " + std::to_string(in.channels) +
                         " channels (amflow images have 3, RGB8, or 1, MONO8)");
  if (in.width < 0 || in.height < 0 ||
      in.data.size() != static_cast<std::size_t>(in.width) * in.height * in.channels)
    return fail(why, "sensor_msgs/Image: data holds " + std::to_string(in.data.size()) +
                         " bytes, not width * height * channels = " + std::to_string(in.width) +
                         " * " + std::to_string(in.height) + " * " + std::to_string(in.channels));
  if (!to_ros_time(in.stamp_ns, o, &out->header.stamp, why)) return false;
  out->header.frame_id = o.raw.camera_frame;
  out->width = static_cast<std::uint32_t>(in.width);
  out->height = static_cast<std::uint32_t>(in.height);
  out->encoding =
      in.channels == 3 ? sensor_msgs::image_encodings::RGB8 : sensor_msgs::image_encodings::MONO8;
  out->is_bigendian = 0;
  out->step = out->width * static_cast<std::uint32_t>(in.channels);
  out->data = in.data;
  return true;
}

bool from_ros(const sensor_msgs::Image& in, const ResolvedOptions& o, ImageData* out,
              std::string* why) {
  namespace enc = sensor_msgs::image_encodings;
  int channels = 0;
  bool swap = false;
  if (in.encoding == enc::RGB8) {
    channels = 3;
  } else if (in.encoding == enc::BGR8) {
    channels = 3;
    swap = true;
  } else if (in.encoding == enc::MONO8) {
    channels = 1;
  } else {
    return fail(why, "sensor_msgs/Image (frame '" + in.header.frame_id + "'): encoding '" +
                         in.encoding + "' is not read (rgb8, bgr8, mono8 are)");
  }
  const std::size_t row = static_cast<std::size_t>(in.width) * channels;
  if (in.step < row || in.data.size() < static_cast<std::size_t>(in.step) * in.height)
    return fail(why, "sensor_msgs/Image (frame '" + in.header.frame_id + "'): step " +
                         std::to_string(in.step) + " and " + std::to_string(in.data.size()) +
                         " bytes do not hold " + std::to_string(in.height) + " rows of " +
                         std::to_string(row) + " bytes");
  if (in.width > static_cast<std::uint32_t>(std::numeric_limits<int>::max()) ||
      in.height > static_cast<std::uint32_t>(std::numeric_limits<int>::max()))
    return fail(why, "sensor_msgs/Image: size out of range");
  out->stamp_ns = from_ros_time(in.header.stamp, o);
  out->width = static_cast<int>(in.width);
  out->height = static_cast<int>(in.height);
  out->channels = channels;
  out->data.resize(row * in.height);
  for (std::uint32_t r = 0; r < in.height; ++r) {
    const std::uint8_t* src = in.data.data() + static_cast<std::size_t>(r) * in.step;
    std::uint8_t* dst = out->data.data() + r * row;
    std::memcpy(dst, src, row);
    if (swap)
      for (std::size_t i = 0; i < row; i += 3) std::swap(dst[i], dst[i + 2]);
  }
  return true;
}

}  // namespace amflow::ros_bridge
