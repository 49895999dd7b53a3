#pragma once
/// @file
/// Static IMU initialisation: gravity direction (roll, pitch) and gyro bias
/// from N samples at rest.

#include <Eigen/Core>
#include <vector>

#include "amflow/lio/imu_propagation.hpp"

namespace amflow::lio {

struct StaticInitOptions {
  int samples = 100;           ///< samples averaged (0.5 s at 200 Hz)
  double max_gyro_std = 0.05;  ///< rad/s per axis: above it the IMU is moving
  double max_accel_std = 0.5;  ///< m/s^2 per axis
};

/// Result of a completed initialisation.
struct StaticInitResult {
  double roll = 0.0, pitch = 0.0;  ///< rad, from the mean specific force
  Eigen::Vector3d gyro_bias = Eigen::Vector3d::Zero();
  Eigen::Vector3d mean_accel = Eigen::Vector3d::Zero();
  double t = 0.0;  ///< time of the last sample used
};

/// Collects samples; done() once `samples` consecutive ones were still.
/// A window that moved is restarted (restarts() counts them). The
/// accelerometer bias cannot be told from a tilt at rest: it is left at 0.
class StaticInitializer {
 public:
  explicit StaticInitializer(const StaticInitOptions& o = {});
  /// Returns true when this sample completed the initialisation.
  bool add(const ImuSample& s);
  bool done() const { return done_; }
  const StaticInitResult& result() const { return res_; }
  int restarts() const { return restarts_; }

 private:
  StaticInitOptions o_;
  std::vector<ImuSample> win_;
  StaticInitResult res_;
  bool done_ = false;
  int restarts_ = 0;
};

}  // namespace amflow::lio
