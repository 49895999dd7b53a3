#pragma once
#include "amflow/message.hpp"

namespace amflow::msgs {

/// One IMU sample, in the IMU's body frame (x forward, y left, z up).
struct Imu {
  static constexpr std::string_view kTypeName = "amflow.msgs.Imu";
  Time stamp;                                                  ///< sample time
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();  ///< rad/s
  /// Specific force (what an accelerometer measures: a - g), m/s^2. At rest
  /// with z up this reads about (0, 0, +9.81).
  Eigen::Vector3d linear_acceleration = Eigen::Vector3d::Zero();
  template <class F>
  static constexpr void fields(F& f) {
    f("stamp", &Imu::stamp, {.unit = "s", .record = Record::kNo});
    f("angular_velocity", &Imu::angular_velocity, {.unit = "rad/s", .frame = "imu"});
    f("linear_acceleration", &Imu::linear_acceleration, {.unit = "m/s^2", .frame = "imu"});
  }
};

}  // namespace amflow::msgs
