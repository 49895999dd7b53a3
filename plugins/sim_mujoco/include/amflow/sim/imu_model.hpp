#pragma once
/// @file
/// MEMS IMU error model: white noise + bias random walk + turn-on bias, per
/// axis, for gyroscope and accelerometer (the Kalibr / Allan-variance model).

#include <Eigen/Core>

#include "amflow/msgs/imu.hpp"
#include "amflow/rng.hpp"

namespace amflow::sim {

/// Parameters in continuous-time (Allan) units. Defaults: Bosch BMI088.
struct ImuNoiseParams {
  double rate = 200.0;  ///< Hz
  /// Gyro noise density: BMI088 datasheet 0.014 deg/s/sqrt(Hz), rad/s/sqrt(Hz).
  double gyro_noise_density = 0.014 * 3.14159265358979323846 / 180.0;
  /// Accelerometer noise density: BMI088 datasheet 175 ug/sqrt(Hz) (at
  /// normal mode, ODR 200-400 Hz), m/s^2/sqrt(Hz).
  double accel_noise_density = 175e-6 * 9.80665;
  /// Bias random walks, rad/s^2/sqrt(Hz) and m/s^3/sqrt(Hz). The datasheet
  /// gives none: these are the order of the Allan-deviation values of
  /// consumer MEMS IMUs of this class (a bias stability of a few deg/h and
  /// ~0.05 mg); a choice, not a measurement.
  double gyro_bias_random_walk = 2.0e-5;
  double accel_bias_random_walk = 3.0e-4;
  /// Turn-on bias std (drawn once per run), rad/s and m/s^2: a third of the
  /// BMI088 limits after soldering (zero-rate offset +/-1 deg/s, zero-g
  /// offset +/-20 mg) would be mostly calibrated out; 0.1 deg/s and 5 mg remain.
  double gyro_turn_on_bias = 0.1 * 3.14159265358979323846 / 180.0;
  double accel_turn_on_bias = 5e-3 * 9.80665;
};

/// Applies the error model to ideal samples taken at `rate`.
/// Discrete model per axis (dt = 1/rate):
///   y_k = x_k + b_k + sigma_d n_k,   sigma_d = N sqrt(rate)
///   b_{k+1} = b_k + sigma_b sqrt(dt) m_k
/// @note real-time safe.
class ImuModel {
 public:
  ImuModel(const ImuNoiseParams& p, std::uint64_t seed);
  /// One noisy sample from the ideal angular velocity (rad/s, body) and
  /// specific force (m/s^2, body); advances the biases by one period.
  msgs::Imu sample(Time stamp, const Eigen::Vector3d& omega, const Eigen::Vector3d& specific_force);
  const Eigen::Vector3d& gyro_bias() const { return bg_; }
  const Eigen::Vector3d& accel_bias() const { return ba_; }
  /// Discrete white-noise std of one sample, rad/s and m/s^2.
  double gyro_sample_std() const;
  double accel_sample_std() const;
  const ImuNoiseParams& params() const { return p_; }

 private:
  ImuNoiseParams p_;
  Rng rng_;
  Eigen::Vector3d bg_, ba_;
};

}  // namespace amflow::sim
