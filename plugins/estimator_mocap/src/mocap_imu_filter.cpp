#include "mocap_imu_filter.hpp"

#include <cmath>

#include "amflow/math/rotation.hpp"

namespace amflow::estimation {

MocapImuFilter::MocapImuFilter(const MocapImuParams& p) : prm_(p) {
  for (auto& P : P_) P = Eigen::Vector3d(1e-4, 1e-2, 1e-2).asDiagonal();
}

const MocapImuFilter::Snapshot* MocapImuFilter::at(Time t) const {
  // Newest first: the sample at or just before t.
  for (std::size_t i = 0; i < hist_count_; ++i) {
    const auto& s = hist_[(hist_head_ + kHistory - 1 - i) % kHistory];
    if (s.t <= t) return &s;
  }
  return hist_count_ ? &hist_[(hist_head_ + kHistory - hist_count_) % kHistory] : nullptr;
}

void MocapImuFilter::imu(Time t, const Eigen::Vector3d& gyro, const Eigen::Vector3d& accel) {
  if (!initialized_) {
    t_ = t;
    x_.omega = gyro;
    return;
  }
  const double dt = (t - t_).seconds();
  t_ = t;
  x_.omega = gyro - bg_;
  if (dt <= 0 || dt > 0.5) return;  // a gap: keep the state, the next mocap corrects it
  // Attitude: integrate the body rate.
  x_.R = x_.R * math::so3_exp(x_.omega * dt);
  // Translation: world acceleration = R f + g, bias in world axes.
  const Eigen::Vector3d a = x_.R * accel + Eigen::Vector3d(0, 0, -prm_.gravity) - ba_;
  x_.p += x_.v * dt + 0.5 * a * dt * dt;
  x_.v += a * dt;
  Eigen::Matrix3d F;
  F << 1, dt, -0.5 * dt * dt, 0, 1, -dt, 0, 0, 1;
  const double qa = prm_.accel_noise * prm_.accel_noise;
  const double qb = prm_.accel_bias_walk * prm_.accel_bias_walk * dt;
  Eigen::Matrix3d Q = Eigen::Matrix3d::Zero();
  Q(0, 0) = 0.25 * dt * dt * dt * dt * qa;
  Q(0, 1) = Q(1, 0) = 0.5 * dt * dt * dt * qa;
  Q(1, 1) = dt * dt * qa;
  Q(2, 2) = qb;
  for (auto& P : P_) P = F * P * F.transpose() + Q;
  hist_[hist_head_] = {t, x_.p, x_.R};
  hist_head_ = (hist_head_ + 1) % kHistory;
  if (hist_count_ < kHistory) ++hist_count_;
}

void MocapImuFilter::mocap(Time stamp, const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
  const Eigen::Matrix3d Rm = q.normalized().toRotationMatrix();
  if (!initialized_) {
    x_.p = p;
    x_.R = Rm;
    x_.v.setZero();
    initialized_ = true;
    last_mocap_ = stamp;
    if (t_ < stamp) t_ = stamp;
    return;
  }
  const double dt_m = std::max(1e-4, (stamp - last_mocap_).seconds());
  last_mocap_ = stamp;
  // Innovations against the estimate at the capture time; the correction
  // is applied to the current estimate (the history moves with it).
  const Snapshot* s = at(stamp);
  const Eigen::Vector3d p_then = s ? s->p : x_.p;
  const Eigen::Matrix3d R_then = s ? s->R : x_.R;
  const Eigen::Vector3d y = p - p_then;
  const double r = prm_.mocap_position_noise * prm_.mocap_position_noise;
  Eigen::Vector3d dp, dv, db;
  for (int i = 0; i < 3; ++i) {
    Eigen::Matrix3d& P = P_[static_cast<std::size_t>(i)];
    const Eigen::Vector3d K = P.col(0) / (P(0, 0) + r);
    dp(i) = K(0) * y(i);
    dv(i) = K(1) * y(i);
    db(i) = K(2) * y(i);
    P = (Eigen::Matrix3d::Identity() - K * Eigen::RowVector3d(1, 0, 0)) * P;
  }
  x_.p += dp;
  x_.v += dv;
  ba_ += db;
  // Attitude: a first-order pull toward the mocap orientation, and the gyro
  // bias from the persistent part of the error.
  const Eigen::Vector3d e = math::so3_log(R_then.transpose() * Rm);  // body frame
  const double ka = std::min(1.0, dt_m / prm_.attitude_time_constant);
  const double kb = dt_m / prm_.gyro_bias_time_constant;
  x_.R = x_.R * math::so3_exp(ka * e);
  // In equilibrium the pull balances the drift: e ~ -(b - bg) tau_att.
  bg_ -= kb * e / prm_.attitude_time_constant;
  for (std::size_t i = 0; i < hist_count_; ++i) {
    auto& h = hist_[(hist_head_ + kHistory - 1 - i) % kHistory];
    h.p += dp;
    h.R = h.R * math::so3_exp(ka * e);
  }
}

}  // namespace amflow::estimation
