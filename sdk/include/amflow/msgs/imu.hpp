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
  template <class L>
  static void layout(L& l) {
    l("stamp", &Imu::stamp);
    l("angular_velocity", &Imu::angular_velocity);
    l("linear_acceleration", &Imu::linear_acceleration);
  }
  template <class V>
  void visit(V& v) const {
    v("angular_velocity", angular_velocity);
    v("linear_acceleration", linear_acceleration);
  }
};

}  // namespace amflow::msgs
