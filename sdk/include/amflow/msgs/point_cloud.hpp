#pragma once
#include <cstdint>
#include <vector>

#include "amflow/message.hpp"

namespace amflow::msgs {

/// One LiDAR return, in the sensor frame at the instant it was measured.
struct Point {
  float x = 0, y = 0, z = 0;  ///< m, sensor frame
  float intensity = 0;        ///< sensor units (reflectivity, 0..255 for Livox)
  float time_offset = 0;      ///< s after the scan's stamp (>= 0): per-point time
  std::uint8_t line = 0;      ///< laser line / channel that measured it
  template <class F>
  static constexpr void fields(F& f) {
    f("x", &Point::x, {.unit = "m", .frame = "lidar"});
    f("y", &Point::y, {.unit = "m", .frame = "lidar"});
    f("z", &Point::z, {.unit = "m", .frame = "lidar"});
    f("intensity", &Point::intensity);  // sensor units
    f("time_offset", &Point::time_offset, {.unit = "s"});
    f("line", &Point::line, {.unit = "1"});
  }
};

/// A LiDAR scan. `stamp` is the time of the scan's first point; each point's
/// own measurement time is `stamp + time_offset`, which is what motion
/// undistortion needs. Frame: the LiDAR's (x forward, y left, z up).
struct PointCloud {
  static constexpr std::string_view kTypeName = "amflow.msgs.PointCloud";
  Time stamp;
  double duration = 0.0;  ///< s covered by the scan (last offset)
  std::vector<Point> points;
  template <class F>
  static constexpr void fields(F& f) {
    f("stamp", &PointCloud::stamp, {.unit = "s", .record = Record::kNo});
    f("duration", &PointCloud::duration, {.unit = "s"});
    f("points", &PointCloud::points, {.record = Record::kCount});
  }
};

}  // namespace amflow::msgs
