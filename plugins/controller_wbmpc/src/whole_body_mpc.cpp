#include "amflow/wbmpc/whole_body_mpc.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "amflow/math/rotation.hpp"

namespace amflow::wbmpc {

namespace {

// State indices of the FK inputs [p, eta, q]: the columns of the FK Jacobians.
constexpr int kFkIdx[10] = {kIdxP, kIdxP + 1, kIdxP + 2, kIdxEta, kIdxEta + 1, kIdxEta + 2,
                            kIdxQ, kIdxQ + 1, kIdxQ + 2, kIdxQ + 3};

Eigen::Vector3d wrapped(const Eigen::Vector3d& a) {
  return {math::wrap_angle(a.x()), math::wrap_angle(a.y()), math::wrap_angle(a.z())};
}

/// Residuals of the EE tracking terms, r = [p_E - p_E^d; log(R_d^T R_E)].
Eigen::Matrix<double, 6, 1> tracking_residual(const arm::WholeBodyFkDerivatives& fk,
                                              const StageReference& ref,
                                              Eigen::Matrix3d* d_world) {
  Eigen::Matrix<double, 6, 1> r;
  r.head<3>() = fk.position - ref.ee_position;
  r.tail<3>() = arm::orientation_residual(ref.ee_rotation, fk.rotation, d_world);
  return r;
}

}  // namespace

const char* to_string(MpcStatus s) {
  switch (s) {
    case MpcStatus::kOk: return "ok";
    case MpcStatus::kFallbackShifted: return "fallback_shifted";
    case MpcStatus::kFallbackHover: return "fallback_hover";
  }
  return "unknown";
}

std::string Summary::brief_report() const {
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "wbmpc: %s, qp %s in %d it (stat %.2e feas %.2e comp %.2e), cost %.6g, "
                "fallbacks %d",
                to_string(status), to_string(qp.status), qp.iterations, qp.res_stationarity,
                qp.res_feasibility, qp.res_complementarity, cost, fallback_count);
  return buf;
}

WholeBodyMpc::WholeBodyMpc(const Options& options, const arm::ArmDescription& arm)
    : opt_(options),
      n_(options.horizon),
      kin_(arm),
      qp_(std::max(options.horizon, 1), options.qp) {
  std::string why;
  if (!opt_.is_valid(&why)) throw std::invalid_argument("wbmpc::Options: " + why);
  if (arm.dof() != kNq) {
    throw std::invalid_argument("WholeBodyMpc: the arm has " + std::to_string(arm.dof()) +
                                " joints, the model has " + std::to_string(kNq));
  }
  model_ = DiscreteModel::exact(opt_.model, opt_.dt);
  u_hover_.setZero();
  u_hover_.segment<kNq>(kIdxQref) = opt_.q_nominal;
  u_prev_ = u_hover_;
  u_out_ = u_hover_;
  xbar_.assign(static_cast<std::size_t>(n_) + 1, StateVector::Zero());
  ubar_.assign(static_cast<std::size_t>(n_), u_hover_);
  ref_.assign(static_cast<std::size_t>(n_) + 1, StageReference{});
  // The model is LTI: its Jacobians go into the QP once, and S = 0 always.
  for (int k = 0; k <= n_; ++k) {
    QpStage& s = qp_.stage(k);
    s.A = model_.A;
    s.B = model_.B;
    s.S.setZero();
  }
  StateVector x0 = StateVector::Zero();
  x0.segment<kNq>(kIdxQ) = opt_.q_nominal;
  initialize(x0);
}

void WholeBodyMpc::rollout_from(const StateVector& x0) {
  xbar_[0] = x0;
  for (int k = 0; k < n_; ++k) {
    const auto i = static_cast<std::size_t>(k);
    xbar_[i + 1].noalias() = model_.A * xbar_[i];
    xbar_[i + 1].noalias() += model_.B * ubar_[i];
  }
}

void WholeBodyMpc::initialize(const StateVector& x0) {
  for (auto& u : ubar_) u = u_hover_;
  rollout_from(x0);
  u_prev_ = u_hover_;
  u_out_ = u_hover_;
  prepared_ = false;
}

void WholeBodyMpc::set_controls(const std::vector<ControlVector>& u) {
  for (int k = 0; k < n_ && k < static_cast<int>(u.size()); ++k) ubar_[static_cast<std::size_t>(k)] = u[static_cast<std::size_t>(k)];
  rollout_from(xbar_[0]);
  prepared_ = false;
}

void WholeBodyMpc::set_reference(int k, const Eigen::Vector3d& ee_position,
                                 const Eigen::Matrix3d& ee_rotation) {
  StageReference& r = ref_[static_cast<std::size_t>(k)];
  r.ee_position = ee_position;
  r.ee_rotation = ee_rotation;
  // Near-level base whose yaw follows the EE reference's yaw.
  r.base_attitude = Eigen::Vector3d(0.0, 0.0, math::rotation_to_euler_zyx(ee_rotation).z());
}

void WholeBodyMpc::set_reference_euler(int k, const Eigen::Vector3d& ee_position,
                                       const Eigen::Vector3d& ee_euler) {
  set_reference(k, ee_position, math::euler_zyx_to_rotation(ee_euler));
}

void WholeBodyMpc::prepare() {
  const ControlVector& wr = opt_.control_weight;
  const ControlVector& wd = opt_.control_rate_weight;
  double cost = 0.0;
  Eigen::Matrix<double, 6, 10> J;
  Eigen::Matrix<double, 6, 1> wt;
  Eigen::Matrix3d d_world;
  // A held arm: its references sit at the hold in the iterate, and a stiff
  // pin (kArmPin, far above any control weight) keeps the QP's step there.
  constexpr double kArmPin = 1e6;
  if (arm_held_)
    for (int k = 0; k < n_; ++k)
      ubar_[static_cast<std::size_t>(k)].segment<kNq>(kIdxQref) = arm_hold_;
  for (int k = 0; k <= n_; ++k) {
    const auto i = static_cast<std::size_t>(k);
    const StateVector& x = xbar_[i];
    const StageReference& ref = ref_[i];
    const StateWeights& W = k < n_ ? opt_.stage : opt_.terminal;
    QpStage& s = qp_.stage(k);

    // EE tracking terms through the whole-body FK (Gauss-Newton: J^T W J).
    kin_.evaluate(x.segment<3>(kIdxP), x.segment<3>(kIdxEta), x.data() + kIdxQ, &fk_);
    const Eigen::Matrix<double, 6, 1> rt = tracking_residual(fk_, ref, &d_world);
    J.topRows<3>() = fk_.d_position;
    J.bottomRows<3>().noalias() = d_world * fk_.d_rotation;
    wt << W.ee_position, W.ee_orientation;
    const Eigen::Matrix<double, 10, 6> JtW = J.transpose() * wt.asDiagonal();
    // lazyProduct: a 10x6x10 product is below what Eigen's blocked GEMM
    // (which it picks for this size) pays off for.
    const Eigen::Matrix<double, 10, 10> H = JtW.lazyProduct(J);
    const Eigen::Matrix<double, 10, 1> g = JtW.lazyProduct(rt);
    cost += rt.dot(wt.cwiseProduct(rt));
    s.Q.setZero();
    s.q.setZero();
    for (int a = 0; a < 10; ++a) {
      s.q(kFkIdx[a]) = g(a);
      for (int b = 0; b < 10; ++b) s.Q(kFkIdx[a], kFkIdx[b]) = H(a, b);
    }
    // State regularisation: ||v||, ||eta - eta_B^d|| (wrapped), ||omega||, ||q - q0||.
    const Eigen::Vector3d rv = x.segment<3>(kIdxV);
    const Eigen::Vector3d re = wrapped(x.segment<3>(kIdxEta) - ref.base_attitude);
    const Eigen::Vector3d rw = x.segment<3>(kIdxOmega);
    const Eigen::Vector4d rq = x.segment<kNq>(kIdxQ) - opt_.q_nominal;
    s.Q.diagonal().segment<3>(kIdxV) += W.velocity;
    s.Q.diagonal().segment<3>(kIdxEta) += W.attitude;
    s.Q.diagonal().segment<3>(kIdxOmega) += W.angular_velocity;
    s.Q.diagonal().segment<kNq>(kIdxQ) += W.joints;
    s.q.segment<3>(kIdxV) += W.velocity.cwiseProduct(rv);
    s.q.segment<3>(kIdxEta) += W.attitude.cwiseProduct(re);
    s.q.segment<3>(kIdxOmega) += W.angular_velocity.cwiseProduct(rw);
    s.q.segment<kNq>(kIdxQ) += W.joints.cwiseProduct(rq);
    cost += rv.dot(W.velocity.cwiseProduct(rv)) + re.dot(W.attitude.cwiseProduct(re)) +
            rw.dot(W.angular_velocity.cwiseProduct(rw)) + rq.dot(W.joints.cwiseProduct(rq));
    if (k >= 1) {
      s.x_lower = opt_.x_lower - x;
      s.x_upper = opt_.x_upper - x;
    }
    if (k < n_) {
      // ||u_k - u0||_R + ||u_k - u_{k-1}||_RDelta; u_k also appears in stage k+1's rate term.
      const ControlVector& u = ubar_[i];
      const ControlVector& u_before = k == 0 ? u_prev_ : ubar_[i - 1];
      const bool has_next = k + 1 < n_;
      const ControlVector ru = u - u_hover_;
      const ControlVector rd = u - u_before;
      ControlVector diag = wr + wd;
      ControlVector grad = wr.cwiseProduct(ru) + wd.cwiseProduct(rd);
      if (has_next) {
        diag += wd;
        grad -= wd.cwiseProduct(ubar_[i + 1] - u);
      }
      if (arm_held_) diag.segment<kNq>(kIdxQref).array() += kArmPin;
      s.R = diag.asDiagonal();
      s.r = grad;
      if (k >= 1) {
        s.C = (-wd).asDiagonal();
      } else {
        s.C.setZero();
      }
      cost += ru.dot(wr.cwiseProduct(ru)) + rd.dot(wd.cwiseProduct(rd));
      s.b = model_.A * x;
      s.b.noalias() += model_.B * u;
      s.b -= xbar_[i + 1];
      s.u_lower = opt_.u_lower - u;
      s.u_upper = opt_.u_upper - u;
    }
  }
  summary_.cost = cost;
  prepared_ = true;
}

const ControlVector& WholeBodyMpc::feedback(const StateVector& x_meas) {
  if (!prepared_) prepare();
  prepared_ = false;
  bool ok = x_meas.allFinite() && !forced_failure_;
  if (ok) {
    qp_.set_initial_state(x_meas - xbar_[0]);
    const QpStatus st = qp_.solve();
    summary_.qp = qp_.summary();
    const QpSummary& q = summary_.qp;
    const bool converged_enough = q.res_stationarity <= opt_.accept_tolerance &&
                                  q.res_feasibility <= opt_.accept_tolerance &&
                                  q.res_complementarity <= opt_.accept_tolerance;
    ok = st == QpStatus::kSolved ||
         (st == QpStatus::kMaxIterations && q.bound_violation <= opt_.accept_tolerance &&
          (opt_.accept_inexact_qp || converged_enough));
    for (int k = 0; ok && k <= n_; ++k) {
      ok = qp_.x(k).allFinite() && (k == n_ || qp_.u(k).allFinite());
    }
  }
  if (ok) {
    // Full SQP-RTI step.
    for (int k = 0; k <= n_; ++k) {
      const auto i = static_cast<std::size_t>(k);
      xbar_[i] += qp_.x(k);
      if (k < n_) ubar_[i] += qp_.u(k);
    }
    summary_.status = MpcStatus::kOk;
    summary_.consecutive_failures = 0;
  } else {
    qp_.reset_warm_start();  // a rejected QP's multipliers are no guide
    ++summary_.fallback_count;
    ++summary_.consecutive_failures;
    bool usable = summary_.consecutive_failures < n_;
    for (int k = 0; usable && k < n_; ++k) usable = ubar_[static_cast<std::size_t>(k)].allFinite();
    if (usable) {
      summary_.status = MpcStatus::kFallbackShifted;
    } else {
      for (auto& u : ubar_) u = u_hover_;
      summary_.status = MpcStatus::kFallbackHover;
    }
    if (x_meas.allFinite()) {
      rollout_from(x_meas);
    } else if (!xbar_[0].allFinite()) {
      xbar_[0].setZero();
      xbar_[0].segment<kNq>(kIdxQ) = opt_.q_nominal;
      rollout_from(xbar_[0]);
    }
  }
  u_out_ = ubar_[0].cwiseMax(opt_.u_lower).cwiseMin(opt_.u_upper);
  if (!u_out_.allFinite()) u_out_ = u_hover_;
  return u_out_;
}

void WholeBodyMpc::advance() {
  u_prev_ = u_out_;
  qp_.shift_warm_start();
  for (int k = 0; k < n_; ++k) {
    const auto i = static_cast<std::size_t>(k);
    xbar_[i] = xbar_[i + 1];
    if (k + 1 < n_) ubar_[i] = ubar_[i + 1];
  }
  const auto last = static_cast<std::size_t>(n_);
  xbar_[last] = model_.A * xbar_[last - 1];
  xbar_[last].noalias() += model_.B * ubar_[last - 1];
  prepared_ = false;
}

double WholeBodyMpc::stage_state_cost(int k, const StateVector& x) const {
  const StageReference& ref = ref_[static_cast<std::size_t>(k)];
  const StateWeights& W = k < n_ ? opt_.stage : opt_.terminal;
  arm::WholeBodyFkDerivatives fk;
  kin_.evaluate(x.segment<3>(kIdxP), x.segment<3>(kIdxEta), x.data() + kIdxQ, &fk);
  const Eigen::Matrix<double, 6, 1> rt = tracking_residual(fk, ref, nullptr);
  Eigen::Matrix<double, 6, 1> wt;
  wt << W.ee_position, W.ee_orientation;
  const Eigen::Vector3d rv = x.segment<3>(kIdxV);
  const Eigen::Vector3d re = wrapped(x.segment<3>(kIdxEta) - ref.base_attitude);
  const Eigen::Vector3d rw = x.segment<3>(kIdxOmega);
  const Eigen::Vector4d rq = x.segment<kNq>(kIdxQ) - opt_.q_nominal;
  return rt.dot(wt.cwiseProduct(rt)) + rv.dot(W.velocity.cwiseProduct(rv)) +
         re.dot(W.attitude.cwiseProduct(re)) + rw.dot(W.angular_velocity.cwiseProduct(rw)) +
         rq.dot(W.joints.cwiseProduct(rq));
}

double WholeBodyMpc::stage_control_cost(int, const ControlVector& u,
                                        const ControlVector& u_before) const {
  const ControlVector ru = u - u_hover_;
  const ControlVector rd = u - u_before;
  return ru.dot(opt_.control_weight.cwiseProduct(ru)) +
         rd.dot(opt_.control_rate_weight.cwiseProduct(rd));
}

double WholeBodyMpc::cost(const std::vector<StateVector>& x,
                          const std::vector<ControlVector>& u) const {
  double c = 0.0;
  for (int k = 0; k <= n_; ++k) {
    const auto i = static_cast<std::size_t>(k);
    c += stage_state_cost(k, x[i]);
    if (k < n_) c += stage_control_cost(k, u[i], k == 0 ? u_prev_ : u[i - 1]);
  }
  return c;
}

double WholeBodyMpc::current_cost() const { return cost(xbar_, ubar_); }

}  // namespace amflow::wbmpc
