#pragma once
/// @file
/// IMU propagation of the LIO state and its error-state covariance.
///
/// Model over one interval dt with the sample (w_m, a_m) held constant
/// (zero-order hold of the sample that starts the interval):
///   R' = R Exp((w_m - b_g) dt)
///   p' = p + v dt + 1/2 (R (a_m - b_a) + g) dt^2
///   v' = v + (R (a_m - b_a) + g) dt
///   b_g, b_a, g, R_IL, t_IL unchanged (biases: random walks).
/// Error state: dx' = F_x dx + F_w w with w = [n_g n_a n_bg n_ba] (12),
/// P' = F_x P F_x^T + F_w Q F_w^T.

#include <Eigen/Core>

#include "amflow/lio/state.hpp"

namespace amflow::lio {

/// One IMU sample: body-frame angular velocity (rad/s) and specific force (m/s^2).
struct ImuSample {
  double t = 0.0;  ///< s
  Eigen::Vector3d gyro = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel = Eigen::Vector3d::Zero();
};

/// Continuous-time (Allan) noise parameters.
struct ImuNoise {
  double gyro_noise = 2.5e-4;        ///< rad/s/sqrt(Hz)
  double accel_noise = 1.7e-3;       ///< m/s^2/sqrt(Hz)
  double gyro_bias_walk = 2e-5;      ///< rad/s^2/sqrt(Hz)
  double accel_bias_walk = 3e-4;     ///< m/s^3/sqrt(Hz)
  bool estimate_extrinsic = false;   ///< add extrinsic process noise (else it stays fixed)
  double extrinsic_rot_walk = 1e-4;  ///< rad/sqrt(s), if estimated
  double extrinsic_pos_walk = 1e-4;  ///< m/sqrt(s), if estimated
};

using JacobianX = Eigen::Matrix<double, kDim, kDim>;
using JacobianW = Eigen::Matrix<double, kDim, 12>;

/// The mean propagation alone (no covariance): what the IMU-rate output
/// and undistortion use. @note real-time safe.
State propagate_mean(const State& x, const Eigen::Vector3d& gyro, const Eigen::Vector3d& accel,
                     double dt);

/// The error-state Jacobians of propagate_mean at (x, gyro, accel, dt).
void propagation_jacobians(const State& x, const Eigen::Vector3d& gyro,
                           const Eigen::Vector3d& accel, double dt, JacobianX* Fx, JacobianW* Fw);

/// Right Jacobian of SO(3): Exp(w + d) ~ Exp(w) Exp(Jr(w) d).
Eigen::Matrix3d so3_right_jacobian(const Eigen::Vector3d& w);

/// Mean and covariance over dt. @note real-time safe.
void propagate(State& x, Covariance& P, const Eigen::Vector3d& gyro, const Eigen::Vector3d& accel,
               double dt, const ImuNoise& noise);

}  // namespace amflow::lio
