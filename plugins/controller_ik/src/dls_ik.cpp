#include "dls_ik.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace amflow::ik {

namespace {
constexpr int kMax = arm::kMaxJacobianDof;
using MatN = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMax, kMax>;
using VecN = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMax, 1>;
using Jac6 = Eigen::Matrix<double, 6, Eigen::Dynamic, 0, 6, kMax>;
}  // namespace

DlsIk::DlsIk(const arm::ArmDescription& arm, const std::vector<double>& q0, DlsIkOptions options)
    : dof_(arm.dof()), kin_(arm), options_(options) {
  if (static_cast<int>(q0.size()) != dof_) {
    throw std::invalid_argument("DlsIk: q0 has " + std::to_string(q0.size()) +
                                " values, the arm has " + std::to_string(dof_) + " joints");
  }
  for (int i = 0; i < dof_; ++i) {
    const auto iu = static_cast<std::size_t>(i);
    lower_[iu] = arm.joints[iu].lower;
    upper_[iu] = arm.joints[iu].upper;
    q0_[iu] = q0[iu];
  }
}

void DlsIk::clamp_to_limits(double* q) const {
  for (int i = 0; i < dof_; ++i) {
    const auto iu = static_cast<std::size_t>(i);
    q[i] = std::clamp(q[i], lower_[iu], upper_[iu]);
  }
}

DlsIkResult DlsIk::solve(const Eigen::Vector3d& p, const Eigen::Vector3d& eta,
                         const Eigen::Vector3d& p_des, const Eigen::Matrix3d& R_des,
                         double* q) const {
  DlsIkResult res;
  clamp_to_limits(q);
  arm::WholeBodyFkDerivatives fk;
  Jac6 J(6, dof_);
  MatN H(dof_, dof_);
  VecN g(dof_), dq(dof_);
  std::array<double, kMax> q_try{};
  const double wp2 = options_.position_weight * options_.position_weight;
  const double wo2 = options_.orientation_weight * options_.orientation_weight;
  const double wq2 = options_.posture_weight * options_.posture_weight;
  const double lambda2 = options_.damping * options_.damping;

  for (int it = 0; it <= options_.iterations; ++it) {
    kin_.evaluate(p, eta, q, &fk);
    Eigen::Matrix3d d_world;
    const Eigen::Vector3d e_p = fk.position - p_des;
    const Eigen::Vector3d e_o = arm::orientation_residual(R_des, fk.rotation, &d_world);
    res.position_error = e_p.norm();
    res.orientation_error = e_o.norm();
    if (it == options_.iterations) break;  // the last pass only evaluates
    J.topRows<3>() = fk.d_position.rightCols(dof_);
    J.bottomRows<3>() = d_world * fk.d_rotation.rightCols(dof_);
    // Normal equations of the weighted, damped problem (dof x dof, SPD).
    H.noalias() = wp2 * J.topRows<3>().transpose() * J.topRows<3>();
    H.noalias() += wo2 * J.bottomRows<3>().transpose() * J.bottomRows<3>();
    g.noalias() = wp2 * J.topRows<3>().transpose() * e_p;
    g.noalias() += wo2 * J.bottomRows<3>().transpose() * e_o;
    for (int i = 0; i < dof_; ++i) {
      H(i, i) += wq2 + lambda2;
      g(i) += wq2 * (q[i] - q0_[static_cast<std::size_t>(i)]);
    }
    dq = -H.llt().solve(g);
    const double step = dq.cwiseAbs().maxCoeff();
    if (step > options_.max_step) dq *= options_.max_step / step;
    bool ok = dq.allFinite();
    for (int i = 0; i < dof_ && ok; ++i) q_try[static_cast<std::size_t>(i)] = q[i] + dq(i);
    if (!ok) {
      res.finite = false;
      break;
    }
    clamp_to_limits(q_try.data());
    std::copy_n(q_try.begin(), dof_, q);
  }
  res.finite =
      res.finite && std::isfinite(res.position_error) && std::isfinite(res.orientation_error);
  return res;
}

}  // namespace amflow::ik
