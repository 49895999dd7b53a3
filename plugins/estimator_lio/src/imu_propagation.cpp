#include "amflow/lio/imu_propagation.hpp"

#include <cmath>

#include "amflow/math/rotation.hpp"

namespace amflow::lio {

using math::skew;
using math::so3_exp;

Eigen::Matrix3d so3_right_jacobian(const Eigen::Vector3d& w) {
  const double th = w.norm();
  const Eigen::Matrix3d W = skew(w);
  if (th < 1e-6) return Eigen::Matrix3d::Identity() - 0.5 * W + W * W / 6.0;
  const double th2 = th * th;
  return Eigen::Matrix3d::Identity() - (1.0 - std::cos(th)) / th2 * W +
         (th - std::sin(th)) / (th2 * th) * W * W;
}

State propagate_mean(const State& x, const Eigen::Vector3d& gyro, const Eigen::Vector3d& accel,
                     double dt) {
  State y = x;
  const Eigen::Vector3d a_w = x.R * (accel - x.ba) + x.g;
  y.R = x.R * so3_exp((gyro - x.bg) * dt);
  y.p = x.p + x.v * dt + 0.5 * a_w * dt * dt;
  y.v = x.v + a_w * dt;
  return y;
}

void propagation_jacobians(const State& x, const Eigen::Vector3d& gyro,
                           const Eigen::Vector3d& accel, double dt, JacobianX* Fx, JacobianW* Fw) {
  using namespace idx;
  const Eigen::Vector3d w = (gyro - x.bg) * dt;
  const Eigen::Matrix3d Jr = so3_right_jacobian(w);
  const Eigen::Matrix3d RAx = x.R * skew(accel - x.ba);  // d(R a)/d(theta) = -R [a]x
  const Eigen::Matrix<double, 3, 2> G = s2_plus_jacobian(x.g);
  const double h = 0.5 * dt * dt;
  if (Fx) {
    JacobianX& F = *Fx;
    F.setIdentity();
    F.block<3, 3>(kRot, kRot) = so3_exp(-w);
    F.block<3, 3>(kRot, kBg) = -Jr * dt;
    F.block<3, 3>(kPos, kRot) = -RAx * h;
    F.block<3, 3>(kPos, kVel) = Eigen::Matrix3d::Identity() * dt;
    F.block<3, 3>(kPos, kBa) = -x.R * h;
    F.block<3, 2>(kPos, kGrav) = G * h;
    F.block<3, 3>(kVel, kRot) = -RAx * dt;
    F.block<3, 3>(kVel, kBa) = -x.R * dt;
    F.block<3, 2>(kVel, kGrav) = G * dt;
  }
  if (Fw) {
    JacobianW& W = *Fw;
    W.setZero();
    W.block<3, 3>(kRot, 0) = -Jr * dt;
    W.block<3, 3>(kPos, 3) = -x.R * h;
    W.block<3, 3>(kVel, 3) = -x.R * dt;
    W.block<3, 3>(kBg, 6) = Eigen::Matrix3d::Identity() * dt;
    W.block<3, 3>(kBa, 9) = Eigen::Matrix3d::Identity() * dt;
  }
}

void propagate(State& x, Covariance& P, const Eigen::Vector3d& gyro, const Eigen::Vector3d& accel,
               double dt, const ImuNoise& n) {
  if (!(dt > 0.0)) return;
  JacobianX Fx;
  JacobianW Fw;
  propagation_jacobians(x, gyro, accel, dt, &Fx, &Fw);
  // Discrete variances of the noise over dt: white noise of a sample held
  // for dt has variance N^2 / dt; a random walk's increment b sqrt(dt) is
  // written here as (b^2 / dt) dt^2 through F_w's dt.
  Eigen::Matrix<double, 12, 1> q;
  q << Eigen::Vector3d::Constant(n.gyro_noise * n.gyro_noise / dt),
      Eigen::Vector3d::Constant(n.accel_noise * n.accel_noise / dt),
      Eigen::Vector3d::Constant(n.gyro_bias_walk * n.gyro_bias_walk / dt),
      Eigen::Vector3d::Constant(n.accel_bias_walk * n.accel_bias_walk / dt);
  x = propagate_mean(x, gyro, accel, dt);
  // F P F^T exploits nothing but stays at 23x23: ~25k flops, a few us.
  P = Fx * P * Fx.transpose() + Fw * q.asDiagonal() * Fw.transpose();
  if (n.estimate_extrinsic) {
    P.block<3, 3>(idx::kExtRot, idx::kExtRot).diagonal().array() +=
        n.extrinsic_rot_walk * n.extrinsic_rot_walk * dt;
    P.block<3, 3>(idx::kExtPos, idx::kExtPos).diagonal().array() +=
        n.extrinsic_pos_walk * n.extrinsic_pos_walk * dt;
  }
  P = 0.5 * (P + P.transpose());
}

}  // namespace amflow::lio
