#pragma once
// Offset-free translation: an estimate of the external force on the base.
//
// The MPC's translational model is m v' = f (gravity excluded, the
// allocation adds it). Wind, a wrong mass or a thrust bias make the real
// vehicle obey m v' = f + d. With d unmodelled, a steady d leaves a steady
// tracking offset that only the cost's balance limits. This observer
// estimates d from the measured velocity and the force that was commanded,
// d_obs = m (v_k - v_{k-1}) / h - f_{k-1}, through a first-order low-pass of
// time constant tau; the node sends f_mpc - d_hat, so that the MPC plans
// with the model it assumes.
//
// In contact the observer is not a disturbance estimate but an integrator:
// a wall balances whatever the vehicle pushes, so with v' = 0 the observed
// force is d_obs = -f_sent and d_hat integrates the MPC's own push into the
// wall, d_hat' = -f_mpc / tau, until its bound (the flips of outdoor seeds
// 366, 529, 585: docs/controllers.md). update()'s `blocked` direction stops
// that: along it the estimate may relax but never add push.
#include <Eigen/Core>
#include <algorithm>
#include <cmath>

namespace amflow::wbmpc {

class ForceDisturbanceObserver {
 public:
  /// mass > 0; time_constant <= 0 turns the observer off (estimate stays 0);
  /// each component of the estimate is kept within +-limit (N).
  ForceDisturbanceObserver(double mass, double time_constant, Eigen::Vector3d limit)
      : mass_(mass), tau_(time_constant), limit_(limit.cwiseAbs()) {}

  bool enabled() const { return tau_ > 0; }

  /// One measurement: the velocity v (world) at time t (s) and the force f
  /// (world, gravity excluded) commanded from t on. The first call only
  /// remembers them. A non-finite input or a non-increasing time is ignored.
  /// integrate = false records the sample but keeps the estimate (paused
  /// while something else, a contact, explains the motion).
  /// blocked: a unit direction (world) along which a contact holds the
  /// vehicle back (the EE lags its reference along it and does not move),
  /// or zero for none. The part of this step's change that would add push
  /// along it (lower d_hat . blocked, since f_sent = f - d_hat) is dropped;
  /// the rest, and any relaxation along it, is kept. A non-unit or
  /// non-finite direction is treated as none.
  void update(double t, const Eigen::Vector3d& v, const Eigen::Vector3d& f, bool integrate = true,
              const Eigen::Vector3d& blocked = Eigen::Vector3d::Zero()) {
    if (!enabled() || !std::isfinite(t) || !v.allFinite() || !f.allFinite()) return;
    if (have_last_ && integrate) {
      const double h = t - t_;
      if (h <= 0) return;
      const Eigen::Vector3d d_obs = mass_ * (v - v_) / h - f_;
      const double beta = 1.0 - std::exp(-h / tau_);
      Eigen::Vector3d delta = beta * (d_obs - d_);
      if (blocked.allFinite() && std::abs(blocked.squaredNorm() - 1.0) < 1e-6) {
        const double along = delta.dot(blocked);
        if (along < 0) delta -= along * blocked;
      }
      d_ += delta;
      d_ = d_.cwiseMax(-limit_).cwiseMin(limit_);
    }
    t_ = t;
    v_ = v;
    f_ = f;
    have_last_ = true;
  }

  /// Replace the force recorded for the last update (the force actually
  /// sent, once the node has computed it from this estimate).
  void set_last_force(const Eigen::Vector3d& f) {
    if (f.allFinite()) f_ = f;
  }

  const Eigen::Vector3d& estimate() const { return d_; }

 private:
  double mass_, tau_;
  Eigen::Vector3d limit_;
  Eigen::Vector3d d_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_ = Eigen::Vector3d::Zero(), f_ = Eigen::Vector3d::Zero();
  double t_ = 0;
  bool have_last_ = false;
};

}  // namespace amflow::wbmpc
