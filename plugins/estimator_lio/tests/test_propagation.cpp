// IMU propagation: the error-state Jacobians against central finite
// differences of the mean propagation on the manifold, and the mean against
// the closed-form motion under a constant acceleration and rotation rate.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <random>

#include "amflow/lio/imu_propagation.hpp"
#include "amflow/math/rotation.hpp"

using namespace amflow::lio;
using amflow::math::so3_exp;

namespace {
State test_state() {
  State x;
  x.R = so3_exp({0.3, -0.2, 1.1});
  x.p = {1, 2, 3};
  x.v = {0.5, -1.0, 0.2};
  x.bg = {0.01, -0.02, 0.005};
  x.ba = {0.1, 0.05, -0.08};
  x.g = 9.81 * Eigen::Vector3d(0.05, -0.03, -1).normalized();
  x.R_IL = so3_exp({3.1, 0, 0});
  x.t_IL = {0, 0, -0.12};
  return x;
}
const Eigen::Vector3d kGyro(0.4, -0.7, 1.3), kAccel(0.8, -0.5, 9.6);
}  // namespace

TEST(LioPropagation, StateJacobianMatchesFiniteDifferences) {
  const State x = test_state();
  const double dt = 0.02, h = 1e-6;  // a long step makes every term count
  JacobianX F;
  propagation_jacobians(x, kGyro, kAccel, dt, &F, nullptr);
  const State y = propagate_mean(x, kGyro, kAccel, dt);
  for (int i = 0; i < kDim; ++i) {
    ErrorVector d = ErrorVector::Zero();
    d(i) = h;
    const ErrorVector fp = propagate_mean(x.plus(d), kGyro, kAccel, dt).minus(y);
    const ErrorVector fm = propagate_mean(x.plus(-d), kGyro, kAccel, dt).minus(y);
    const ErrorVector col = (fp - fm) / (2 * h);
    EXPECT_LT((col - F.col(i)).cwiseAbs().maxCoeff(), 1e-6)
        << "column " << i << "\nfd " << col.transpose() << "\nF  " << F.col(i).transpose();
  }
}

TEST(LioPropagation, NoiseJacobianMatchesFiniteDifferences) {
  // w = [n_g n_a n_bg n_ba]: gyro/accel noise enter as -n in the measurement
  // (w_m = w + b + n), bias walks as db = n dt.
  const State x = test_state();
  const double dt = 0.02, h = 1e-6;
  JacobianW W;
  propagation_jacobians(x, kGyro, kAccel, dt, nullptr, &W);
  const State y = propagate_mean(x, kGyro, kAccel, dt);
  auto with_noise = [&](const Eigen::Matrix<double, 12, 1>& n) {
    State x0 = x;
    State out = propagate_mean(x0, kGyro - n.segment<3>(0), kAccel - n.segment<3>(3), dt);
    out.bg += n.segment<3>(6) * dt;
    out.ba += n.segment<3>(9) * dt;
    return out.minus(y);
  };
  for (int i = 0; i < 12; ++i) {
    Eigen::Matrix<double, 12, 1> n = Eigen::Matrix<double, 12, 1>::Zero();
    n(i) = h;
    const ErrorVector col = (with_noise(n) - with_noise(-n)) / (2 * h);
    EXPECT_LT((col - W.col(i)).cwiseAbs().maxCoeff(), 1e-6) << "column " << i;
  }
}

TEST(LioPropagation, RightJacobianMatchesFiniteDifferences) {
  const Eigen::Vector3d w(0.5, -1.2, 0.8);
  const Eigen::Matrix3d Jr = so3_right_jacobian(w);
  const double h = 1e-6;
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector3d e = Eigen::Vector3d::Unit(i) * h;
    const Eigen::Vector3d fd = (amflow::math::so3_log(so3_exp(w).transpose() * so3_exp(w + e)) -
                                amflow::math::so3_log(so3_exp(w).transpose() * so3_exp(w - e))) /
                               (2 * h);
    EXPECT_LT((fd - Jr.col(i)).norm(), 1e-7);
  }
}

TEST(LioPropagation, ConstantAccelerationAndRateMatchClosedForm) {
  // Level start, yaw rate 0.5 rad/s, world acceleration (0.3, -0.2, 0.1):
  // the IMU reads the body-frame specific force; 2 s at 200 Hz.
  State x;
  const Eigen::Vector3d a_w(0.3, -0.2, 0.1), wz(0, 0, 0.5), v0(1, 0, 0);
  x.v = v0;
  Covariance P = Covariance::Identity() * 1e-6;
  const double dt = 0.005;
  for (int k = 0; k < 400; ++k) {
    const double t = k * dt;
    const Eigen::Matrix3d R = so3_exp(wz * t);
    // R_k f = a_w - g exactly: the zero-order hold is exact for this motion.
    const Eigen::Vector3d f = R.transpose() * (a_w - x.g);
    propagate(x, P, wz, f, dt, ImuNoise{});
  }
  const double T = 2.0;
  EXPECT_LT(amflow::math::so3_log(x.R.transpose() * so3_exp(wz * T)).norm(), 1e-12);
  EXPECT_LT((x.v - (v0 + a_w * T)).norm(), 1e-9);
  EXPECT_LT((x.p - (v0 * T + 0.5 * a_w * T * T)).norm(), 1e-9);
  // The covariance stays symmetric positive definite and grew.
  EXPECT_LT((P - P.transpose()).norm(), 1e-15);
  Eigen::SelfAdjointEigenSolver<Covariance> es(P);
  EXPECT_GT(es.eigenvalues().minCoeff(), 0.0);
  EXPECT_GT(P(idx::kPos, idx::kPos), 1e-6);
}
