#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "amflow/wbmpc/ocp_qp.hpp"

namespace amflow::wbmpc {

namespace {
constexpr double kNoBound = 1e20;

template <class V>
double inf_norm(const V& v) {
  return v.cwiseAbs().maxCoeff();
}
}  // namespace

const char* to_string(QpStatus s) {
  switch (s) {
    case QpStatus::kSolved: return "solved";
    case QpStatus::kMaxIterations: return "max_iterations";
    case QpStatus::kNumericalFailure: return "numerical_failure";
  }
  return "unknown";
}

RiccatiIpm::RiccatiIpm(int horizon, const IpmOptions& options)
    : n_(horizon), opt_(options) {
  if (horizon < 1) throw std::invalid_argument("RiccatiIpm: horizon must be >= 1");
  data_.resize(static_cast<std::size_t>(horizon) + 1);
  work_.resize(static_cast<std::size_t>(horizon) + 1);
}

void RiccatiIpm::initialize() {
  // Start from u = 0 rolled out through the dynamics: every later iterate is a
  // convex combination of dynamically feasible points, so the equality
  // constraints hold throughout and only the bounds are treated by the IPM.
  n_bounds_ = 0;
  const double s0 = opt_.initial_slack;
  w(0).x = x_init_;
  for (int k = 0; k <= n_; ++k) {
    Work& wk = w(k);
    const QpStage& d = stage(k);
    wk.u.setZero();
    wk.pi.setZero();
    if (k < n_) w(k + 1).x.noalias() = d.A * wk.x + d.b;
    wk.lb << d.x_lower, d.u_lower;
    wk.ub << d.x_upper, d.u_upper;
    for (int i = 0; i < kNz; ++i) {
      const bool exists = i < kNx ? k >= 1 : k < n_;
      const double z = i < kNx ? wk.x(i) : wk.u(i - kNx);
      const bool has_l = exists && wk.lb(i) > -kNoBound;
      const bool has_u = exists && wk.ub(i) < kNoBound;
      wk.has_lb(i) = has_l ? 1.0 : 0.0;
      wk.has_ub(i) = has_u ? 1.0 : 0.0;
      wk.sl(i) = has_l ? std::max(z - wk.lb(i), s0) : 1.0;
      wk.su(i) = has_u ? std::max(wk.ub(i) - z, s0) : 1.0;
      wk.ll(i) = has_l ? s0 : 0.0;
      wk.lu(i) = has_u ? s0 : 0.0;
      n_bounds_ += (has_l ? 1 : 0) + (has_u ? 1 : 0);
    }
  }
}

bool RiccatiIpm::factorize() {
  for (int k = 0; k <= n_; ++k) {
    Work& wk = w(k);
    wk.sigma = wk.ll.cwiseQuotient(wk.sl) + wk.lu.cwiseQuotient(wk.su);
  }
  Work& wn0 = w(n_);
  wn0.Pxx = stage(n_).Q;
  wn0.Pxx.diagonal() += wn0.sigma.head<kNx>();
  wn0.Pxw.setZero();
  wn0.Pww.setZero();
  Eigen::Matrix<double, kNu, kNu> Hu;
  Eigen::Matrix<double, kNu, kNx> Hux;
  StateMatrix PA;
  for (int k = n_ - 1; k >= 0; --k) {
    Work& wk = w(k);
    const Work& wn = w(k + 1);
    const QpStage& d = stage(k);
    wk.G.noalias() = d.B.transpose() * wn.Pxx;
    wk.G += wn.Pxw.transpose();
    Hu = d.R + wn.Pww;
    Hu.noalias() += wk.G * d.B;
    Hu.noalias() += d.B.transpose() * wn.Pxw;
    Hu.diagonal() += wk.sigma.tail<kNu>();
    Hu.diagonal().array() += opt_.regularization;
    Hux = d.S;
    Hux.noalias() += wk.G * d.A;
    wk.llt.compute(Hu);
    if (wk.llt.info() != Eigen::Success) return false;
    wk.M = Hux;
    wk.llt.matrixL().solveInPlace(wk.M);
    if (k >= 1) {
      wk.Nw = d.C;
      wk.llt.matrixL().solveInPlace(wk.Nw);
    } else {
      wk.Nw.setZero();
    }
    PA.noalias() = wn.Pxx * d.A;
    wk.Pxx = d.Q;
    wk.Pxx.diagonal() += wk.sigma.head<kNx>();
    wk.Pxx.noalias() += d.A.transpose() * PA;
    wk.Pxx.noalias() -= wk.M.transpose() * wk.M;
    wk.Pxw.noalias() = -wk.M.transpose() * wk.Nw;
    wk.Pww.noalias() = -wk.Nw.transpose() * wk.Nw;
  }
  return true;
}

void RiccatiIpm::solve_vectors() {
  Work& wn0 = w(n_);
  wn0.px = wn0.g_mod.head<kNx>();
  wn0.pw.setZero();
  ControlVector hu;
  for (int k = n_ - 1; k >= 0; --k) {
    Work& wk = w(k);
    const Work& wn = w(k + 1);
    const QpStage& d = stage(k);
    hu = wk.g_mod.tail<kNu>() + wn.pw;
    hu.noalias() += d.B.transpose() * wn.px;
    wk.px = wk.g_mod.head<kNx>();
    wk.px.noalias() += d.A.transpose() * wn.px;
    wk.m = hu;
    wk.llt.matrixL().solveInPlace(wk.m);
    wk.px.noalias() -= wk.M.transpose() * wk.m;
    wk.pw.noalias() = -wk.Nw.transpose() * wk.m;
  }
  w(0).x_new.setZero();
  for (int k = 0; k < n_; ++k) {
    Work& wk = w(k);
    Work& wn = w(k + 1);
    const QpStage& d = stage(k);
    hu = wk.m;
    hu.noalias() += wk.M * wk.x_new;
    if (k >= 1) hu.noalias() += wk.Nw * w(k - 1).u_new;
    wk.llt.matrixU().solveInPlace(hu);
    wk.u_new = -hu;
    wn.x_new.noalias() = d.A * wk.x_new;
    wn.x_new.noalias() += d.B * wk.u_new;
    wn.pi_new = wn.px;
    wn.pi_new.noalias() += wn.Pxx * wn.x_new;
    wn.pi_new.noalias() += wn.Pxw * wk.u_new;
  }
  w(n_).u_new.setZero();
}

// Right-hand side of the Newton system in step form. The step (dz, dpi)
// solves  min 1/2 dz^T (H + Sigma) dz + (r_z + c)^T dz  s.t. the dynamics with
// zero offsets and dx_0 = 0 (the iterates are dynamically feasible), where
// r_z is the Lagrangian gradient and, with r_l = z - lb - s_l and
// r_cl = s_l l_l (+ ds_aff dl_aff) - sigma mu (same for the upper side),
//   c = (r_cl + l_l r_l) / s_l - (r_cu + l_u r_u) / s_u.
// The step form keeps the right-hand side small near the solution, which
// avoids the cancellation of the full-point form when Sigma grows large.
void RiccatiIpm::build_gradient(double sigma_mu, bool corrector) {
  StageVector z, rl, ru;
  for (int k = 0; k <= n_; ++k) {
    Work& wk = w(k);
    z << wk.x, wk.u;
    rl = z - wk.lb - wk.sl;
    ru = wk.ub - z - wk.su;
    wk.rcl = wk.sl.cwiseProduct(wk.ll).array() - sigma_mu;
    wk.rcu = wk.su.cwiseProduct(wk.lu).array() - sigma_mu;
    if (corrector) {
      wk.rcl += wk.dsl_aff.cwiseProduct(wk.dll_aff);
      wk.rcu += wk.dsu_aff.cwiseProduct(wk.dlu_aff);
    }
    wk.g_mod = wk.rz;
    wk.g_mod.array() +=
        wk.has_lb.array() * (wk.rcl.array() + wk.ll.array() * rl.array()) / wk.sl.array();
    wk.g_mod.array() -=
        wk.has_ub.array() * (wk.rcu.array() + wk.lu.array() * ru.array()) / wk.su.array();
  }
}

double RiccatiIpm::step_length(double* mu_aff, bool affine) {
  // Uses x_new/u_new (z+) and the r_cl/r_cu of build_gradient; writes the
  // slack and multiplier steps into d*_aff (the affine ones are kept for the
  // corrector's right-hand side, which has been built by then).
  double alpha = 1.0;
  StageVector z, dz, rl, ru, dsl, dsu, dll, dlu;
  for (int k = 0; k <= n_; ++k) {
    Work& wk = w(k);
    z << wk.x, wk.u;
    dz << wk.x_new, wk.u_new;
    rl = z - wk.lb - wk.sl;
    ru = wk.ub - z - wk.su;
    dsl = wk.has_lb.cwiseProduct(dz + rl);
    dsu = wk.has_ub.cwiseProduct(ru - dz);
    dll = wk.has_lb.array() * (-wk.rcl.array() - wk.ll.array() * dsl.array()) / wk.sl.array();
    dlu = wk.has_ub.array() * (-wk.rcu.array() - wk.lu.array() * dsu.array()) / wk.su.array();
    for (int i = 0; i < kNz; ++i) {
      if (dsl(i) < 0) alpha = std::min(alpha, -wk.sl(i) / dsl(i));
      if (dsu(i) < 0) alpha = std::min(alpha, -wk.su(i) / dsu(i));
      if (dll(i) < 0) alpha = std::min(alpha, -wk.ll(i) / dll(i));
      if (dlu(i) < 0) alpha = std::min(alpha, -wk.lu(i) / dlu(i));
    }
    wk.dsl_aff = dsl;
    wk.dsu_aff = dsu;
    wk.dll_aff = dll;
    wk.dlu_aff = dlu;
  }
  if (affine) {
    double s = 0.0;
    for (int k = 0; k <= n_; ++k) {
      const Work& wk = w(k);
      s += ((wk.sl + alpha * wk.dsl_aff).cwiseProduct(wk.ll + alpha * wk.dll_aff)).dot(wk.has_lb);
      s += ((wk.su + alpha * wk.dsu_aff).cwiseProduct(wk.lu + alpha * wk.dlu_aff)).dot(wk.has_ub);
    }
    *mu_aff = s / std::max(n_bounds_, 1);
  }
  return alpha;
}

void RiccatiIpm::compute_residuals() {
  double stat = 0.0, feas = 0.0, comp = 0.0;
  ControlVector ru;
  StateVector rx;
  for (int k = 0; k <= n_; ++k) {
    Work& wk = w(k);
    const QpStage& d = stage(k);
    wk.rz.setZero();
    if (k < n_) {
      const Work& wn = w(k + 1);
      ru = d.r - wk.ll.tail<kNu>() + wk.lu.tail<kNu>();
      ru.noalias() += d.R * wk.u;
      ru.noalias() += d.S * wk.x;
      ru.noalias() += d.B.transpose() * wn.pi;
      if (k >= 1) ru.noalias() += d.C * w(k - 1).u;
      if (k + 1 <= n_ - 1) ru.noalias() += stage(k + 1).C.transpose() * wn.u;
      stat = std::max(stat, inf_norm(ru));
      wk.rz.tail<kNu>() = ru;
      rx = wn.x - d.b;
      rx.noalias() -= d.A * wk.x;
      rx.noalias() -= d.B * wk.u;
      feas = std::max(feas, inf_norm(rx));
    }
    if (k >= 1) {
      rx = d.q - wk.pi - wk.ll.head<kNx>() + wk.lu.head<kNx>();
      rx.noalias() += d.Q * wk.x;
      if (k < n_) {
        rx.noalias() += d.S.transpose() * wk.u;
        rx.noalias() += d.A.transpose() * w(k + 1).pi;
      }
      stat = std::max(stat, inf_norm(rx));
      wk.rz.head<kNx>() = rx;
    }
    StageVector z;
    z << wk.x, wk.u;
    feas = std::max(feas, inf_norm(wk.has_lb.cwiseProduct(z - wk.lb - wk.sl)));
    feas = std::max(feas, inf_norm(wk.has_ub.cwiseProduct(wk.ub - z - wk.su)));
    comp += wk.sl.cwiseProduct(wk.ll).dot(wk.has_lb) + wk.su.cwiseProduct(wk.lu).dot(wk.has_ub);
  }
  summary_.res_stationarity = stat;
  summary_.res_feasibility = feas;
  summary_.res_complementarity = n_bounds_ > 0 ? comp / n_bounds_ : 0.0;
}

QpStatus RiccatiIpm::solve() {
  summary_ = QpSummary{};
  initialize();
  for (int it = 0;; ++it) {
    compute_residuals();
    summary_.iterations = it;
    const bool finite = std::isfinite(summary_.res_stationarity) &&
                        std::isfinite(summary_.res_feasibility) &&
                        std::isfinite(summary_.res_complementarity);
    if (!finite) return summary_.status = QpStatus::kNumericalFailure;
    if (summary_.res_stationarity <= opt_.tol_stationarity &&
        summary_.res_feasibility <= opt_.tol_feasibility &&
        summary_.res_complementarity <= opt_.tol_complementarity) {
      return summary_.status = QpStatus::kSolved;
    }
    if (it >= opt_.max_iterations) return summary_.status = QpStatus::kMaxIterations;
    if (!factorize()) return summary_.status = QpStatus::kNumericalFailure;
    const double mu = summary_.res_complementarity;
    double alpha = 1.0;
    if (n_bounds_ > 0) {
      // Predictor (affine scaling) step, then the centred corrector.
      double mu_aff = 0.0;
      build_gradient(0.0, false);
      solve_vectors();
      step_length(&mu_aff, true);
      const double ratio = mu > 0 ? std::min(1.0, mu_aff / mu) : 0.0;
      const double sigma = ratio * ratio * ratio;
      build_gradient(sigma * mu, true);
      solve_vectors();
      alpha = std::min(1.0, opt_.fraction_to_boundary * step_length(nullptr, false));
    } else {
      build_gradient(0.0, false);
      solve_vectors();
      for (int k = 0; k <= n_; ++k) {
        w(k).dsl_aff.setZero();
        w(k).dsu_aff.setZero();
        w(k).dll_aff.setZero();
        w(k).dlu_aff.setZero();
      }
    }
    for (int k = 0; k <= n_; ++k) {
      Work& wk = w(k);
      wk.x += alpha * wk.x_new;
      wk.u += alpha * wk.u_new;
      wk.pi += alpha * wk.pi_new;
      wk.sl += alpha * wk.dsl_aff;
      wk.su += alpha * wk.dsu_aff;
      wk.ll += alpha * wk.dll_aff;
      wk.lu += alpha * wk.dlu_aff;
    }
  }
}

}  // namespace amflow::wbmpc
