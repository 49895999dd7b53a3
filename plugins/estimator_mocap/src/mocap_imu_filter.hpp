#pragma once
/// @file
/// Fuses motion-capture poses with an IMU into the base state the
/// controllers use: a per-axis Kalman filter on [position, velocity,
/// accelerometer bias] driven by the IMU's world acceleration, and an
/// attitude filter that integrates the gyro and is pulled to the mocap
/// orientation (with gyro-bias estimation). Mocap samples arrive late
/// (latency): innovations are formed against the estimate at the capture
/// time, kept in a short history. Plain class, no engine code.

#include <Eigen/Geometry>
#include <array>
#include <cstddef>

#include "amflow/time.hpp"

namespace amflow::estimation {

struct MocapImuParams {
  double accel_noise = 0.05;        ///< accelerometer white noise as process noise, m/s^2 (rms per sample)
  double accel_bias_walk = 1e-3;    ///< accel bias random walk, m/s^2 per sqrt(s)
  double mocap_position_noise = 0.001;  ///< m
  double attitude_time_constant = 0.05; ///< s: how fast the attitude follows the mocap
  double gyro_bias_time_constant = 5.0; ///< s
  double gravity = 9.81;            ///< m/s^2
};

/// One estimate.
struct MocapImuEstimate {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();      ///< world, m
  Eigen::Vector3d v = Eigen::Vector3d::Zero();      ///< world, m/s
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  ///< world_R_body
  Eigen::Vector3d omega = Eigen::Vector3d::Zero();  ///< body, rad/s (bias removed)
};

class MocapImuFilter {
 public:
  explicit MocapImuFilter(const MocapImuParams& p = {});

  /// One IMU sample (body frame; specific force, rad/s) at time t.
  /// Before the first mocap pose the filter only records the time.
  /// @note real-time safe.
  void imu(Time t, const Eigen::Vector3d& gyro, const Eigen::Vector3d& accel);
  /// One mocap pose captured at `stamp` (possibly in the past).
  /// @note real-time safe.
  void mocap(Time stamp, const Eigen::Vector3d& p, const Eigen::Quaterniond& q);

  bool initialized() const { return initialized_; }
  const MocapImuEstimate& estimate() const { return x_; }
  Time time() const { return t_; }
  Time last_mocap() const { return last_mocap_; }
  const Eigen::Vector3d& accel_bias() const { return ba_; }
  const Eigen::Vector3d& gyro_bias() const { return bg_; }

 private:
  struct Snapshot {
    Time t;
    Eigen::Vector3d p;
    Eigen::Matrix3d R;
  };
  const Snapshot* at(Time t) const;

  MocapImuParams prm_;
  bool initialized_ = false;
  Time t_, last_mocap_;
  MocapImuEstimate x_;
  Eigen::Vector3d ba_ = Eigen::Vector3d::Zero(), bg_ = Eigen::Vector3d::Zero();
  /// Per axis covariance of [p, v, b] (the axes are decoupled in world).
  std::array<Eigen::Matrix3d, 3> P_;
  static constexpr std::size_t kHistory = 64;  ///< 0.32 s at 200 Hz
  std::array<Snapshot, kHistory> hist_{};
  std::size_t hist_head_ = 0, hist_count_ = 0;
};

}  // namespace amflow::estimation
