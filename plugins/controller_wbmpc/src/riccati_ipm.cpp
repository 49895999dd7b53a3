#include <algorithm>
#include <cmath>
#include <cstring>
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

void RiccatiIpm::analyze() {
  for (int k = 0; k < n_; ++k) {
    Work& wk = w(k);
    const QpStage& d = stage(k);
    // A and B are usually constant (exact LTI discretisation): re-scan only
    // when they changed.
    // (memcmp: bit-identical, so -0.0 or NaN changes re-scan, conservatively.)
    if (!wk.analyzed || std::memcmp(d.A.data(), wk.A_seen.data(), sizeof(double) * kNx * kNx) != 0 ||
        std::memcmp(d.B.data(), wk.B_seen.data(), sizeof(double) * kNx * kNu) != 0) {
      wk.A.assign(d.A);
      wk.B.assign(d.B);
      wk.A_seen = d.A;
      wk.B_seen = d.B;
      wk.analyzed = true;
    }
    wk.S_zero = d.S.isZero(0.0);
    wk.C_lower = d.C.triangularView<Eigen::StrictlyUpper>().toDenseMatrix().isZero(0.0);
  }
}

void RiccatiIpm::initialize() {
  // Start from u = 0 rolled out through the dynamics: every later iterate is a
  // convex combination of dynamically feasible points, so the equality
  // constraints hold throughout and only the bounds are treated by the IPM.
  n_bounds_ = 0;
  const bool warm = opt_.warm_start && warm_valid_;
  const double s0 = warm ? opt_.warm_start_floor : opt_.initial_slack;
  w(0).x = x_init_;
  for (int k = 0; k <= n_; ++k) {
    Work& wk = w(k);
    const QpStage& d = stage(k);
    wk.u.setZero();
    wk.pi.setZero();
    if (k < n_) {
      StateVector& xn = w(k + 1).x;
      xn = d.b;
      wk.A.mul_add(wk.x, xn);
    }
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
      wk.ll(i) = has_l ? (warm ? std::max(wk.ll(i), s0) : s0) : 0.0;
      wk.lu(i) = has_u ? (warm ? std::max(wk.lu(i), s0) : s0) : 0.0;
      n_bounds_ += (has_l ? 1 : 0) + (has_u ? 1 : 0);
    }
  }
}

// Backward Riccati recursion on the value function
//   V_k(x, w) = 1/2 [x; w]^T [Pxx Pxw; Pxw^T Pww] [x; w] + [px; pw]^T [x; w],
// w = u_{k-1}. With V_{k+1} evaluated at x+ = A x + B u, w+ = u:
//   Hu  = R + Sigma_u + B^T Pxx B + B^T Pxw + Pxw^T B + Pww,  Hu = L L^T
//   Hux = S + (B^T Pxx + Pxw^T) A,                           M  = L^{-1} Hux
//   Huw = C,                                                 Nw = L^{-1} C
//   Pxx_k = Q + Sigma_x + A^T Pxx A - M^T M,  Pxw_k = -M^T Nw,  Pww_k = -Nw^T Nw.
// A and B are applied through their structural non-zeros.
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
  // Products with the sparse A, B are taken column by column (contiguous
  // axpys); where a product needs rows, a transposed copy is made first.
  Eigen::Matrix<double, kNx, kNu> GT;   // Pxx B + Pxw
  Eigen::Matrix<double, kNu, kNx> G;    // its transpose, B^T Pxx + Pxw^T
  Eigen::Matrix<double, kNu, kNx> PxwT;
  Eigen::Matrix<double, kNu, kNu> X;
  Eigen::Matrix<double, kNu, kNx> Hux;
  Eigen::Matrix<double, kNx, kNx> PA;   // Pxx A
  Eigen::Matrix<double, kNx, kNx> PAt;  // (Pxx A)^T = A^T Pxx
  for (int k = n_ - 1; k >= 0; --k) {
    Work& wk = w(k);
    const Work& wn = w(k + 1);
    const QpStage& d = stage(k);
    const auto& As = wk.A;
    const auto& Bs = wk.B;
    GT = wn.Pxw;
    Bs.right_mul_add(wn.Pxx, GT);
    G = GT.transpose();
    PxwT = wn.Pxw.transpose();
    // Hu = R + Pww + G B + B^T Pxw  (G B = B^T Pxx B + Pxw^T B).
    wk.L = d.R + wn.Pww;
    Bs.right_mul_add(G, wk.L);
    X.setZero();
    Bs.right_mul_add(PxwT, X);  // Pxw^T B
    wk.L += X.transpose();
    wk.L.diagonal() += wk.sigma.tail<kNu>();
    wk.L.diagonal().array() += opt_.regularization;
    // Hux = S + G A, then M = L^{-1} Hux (row-major).
    if (wk.S_zero) {
      Hux.setZero();
    } else {
      Hux = d.S;
    }
    As.right_mul_add(G, Hux);
    wk.M = Hux;
    if (!detail::cholesky_in_place<kNu>(wk.L, wk.L_inv_diag)) return false;
    detail::forward_solve_rows<kNu>(wk.L, wk.L_inv_diag, wk.M);
    if (k == 0) break;  // V_0 is never used: x_0 is fixed
    wk.Nw = d.C;
    detail::forward_solve_rows<kNu>(wk.L, wk.L_inv_diag, wk.Nw);
    PA.setZero();
    As.right_mul_add(wn.Pxx, PA);
    PAt = PA.transpose();
    wk.Pxx = d.Q;
    As.right_mul_add(PAt, wk.Pxx);  // + A^T Pxx A
    wk.Pxx.diagonal() += wk.sigma.head<kNx>();
    detail::sub_ata_lower<kNu, kNx>(wk.M, wk.Pxx);
    // Nw = L^{-1} C is lower triangular when C is (L is): the rank updates
    // then skip its structural zeros.
    wk.Pxw.setZero();
    wk.Pww.setZero();
    if (wk.C_lower) {
      detail::sub_at_b<kNu, kNx, kNu, true>(wk.M, wk.Nw, wk.Pxw);
      detail::sub_ata_lower<kNu, kNu, true>(wk.Nw, wk.Pww);
    } else {
      detail::sub_at_b<kNu, kNx, kNu>(wk.M, wk.Nw, wk.Pxw);
      detail::sub_ata_lower<kNu, kNu>(wk.Nw, wk.Pww);
    }
  }
  return true;
}

// Backward pass on the gradient of V_k, then the forward pass: the Newton
// step (dx, du, dpi) with dx_0 = 0 into x_new, u_new, pi_new.
void RiccatiIpm::solve_vectors(bool with_multipliers) {
  Work& wn0 = w(n_);
  wn0.px = wn0.g_mod.head<kNx>();
  wn0.pw.setZero();
  for (int k = n_ - 1; k >= 0; --k) {
    Work& wk = w(k);
    const Work& wn = w(k + 1);
    wk.m = wk.g_mod.tail<kNu>() + wn.pw;
    wk.B.tmul_add(wn.px, wk.m);
    detail::forward_solve<kNu>(wk.L, wk.L_inv_diag, wk.m);
    if (k == 0) break;
    wk.px = wk.g_mod.head<kNx>();
    wk.A.tmul_add(wn.px, wk.px);
    wk.px.noalias() -= wk.M.transpose().lazyProduct(wk.m);
    wk.pw.noalias() = -wk.Nw.transpose().lazyProduct(wk.m);
  }
  w(0).x_new.setZero();
  ControlVector t;
  for (int k = 0; k < n_; ++k) {
    Work& wk = w(k);
    Work& wn = w(k + 1);
    t = wk.m;
    t.noalias() += wk.M.lazyProduct(wk.x_new);
    if (k >= 1) t.noalias() += wk.Nw.lazyProduct(w(k - 1).u_new);
    detail::backward_solve_transposed<kNu>(wk.L, wk.L_inv_diag, t);
    wk.u_new = -t;
    wn.x_new.setZero();
    wk.A.mul_add(wk.x_new, wn.x_new);
    wk.B.mul_add(wk.u_new, wn.x_new);
    if (with_multipliers) {
      wn.pi_new = wn.px;
      wn.pi_new.noalias() += wn.Pxx.lazyProduct(wn.x_new);
      wn.pi_new.noalias() += wn.Pxw.lazyProduct(wk.u_new);
    }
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
  double max_ratio = 1.0;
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
    // Largest alpha <= 1 keeping s, l > 0 is 1 / max(1, max(-d/v)); written
    // branch-free (inactive entries have d = 0; their l = 0 is replaced by 1).
    const auto no_l = 1.0 - wk.has_lb.array();
    const auto no_u = 1.0 - wk.has_ub.array();
    const double worst = std::max(
        std::max((-dsl.array() / wk.sl.array()).maxCoeff(), (-dsu.array() / wk.su.array()).maxCoeff()),
        std::max((-dll.array() / (wk.ll.array() + no_l)).maxCoeff(),
                 (-dlu.array() / (wk.lu.array() + no_u)).maxCoeff()));
    max_ratio = std::max(max_ratio, worst);
    wk.dsl_aff = dsl;
    wk.dsu_aff = dsu;
    wk.dll_aff = dll;
    wk.dlu_aff = dlu;
  }
  const double alpha = 1.0 / max_ratio;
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
  StageVector z;
  for (int k = 0; k <= n_; ++k) {
    Work& wk = w(k);
    const QpStage& d = stage(k);
    wk.rz.setZero();
    if (k < n_) {
      const Work& wn = w(k + 1);
      ru = d.r - wk.ll.tail<kNu>() + wk.lu.tail<kNu>();
      ru.noalias() += d.R.lazyProduct(wk.u);
      if (!wk.S_zero) ru.noalias() += d.S.lazyProduct(wk.x);
      wk.B.tmul_add(wn.pi, ru);
      if (k >= 1) ru.noalias() += d.C.lazyProduct(w(k - 1).u);
      if (k + 1 <= n_ - 1) ru.noalias() += stage(k + 1).C.transpose().lazyProduct(wn.u);
      stat = std::max(stat, inf_norm(ru));
      wk.rz.tail<kNu>() = ru;
      rx = wn.x - d.b;
      StateVector ax = StateVector::Zero();
      wk.A.mul_add(wk.x, ax);
      wk.B.mul_add(wk.u, ax);
      feas = std::max(feas, inf_norm(rx - ax));
    }
    if (k >= 1) {
      rx = d.q - wk.pi - wk.ll.head<kNx>() + wk.lu.head<kNx>();
      rx.noalias() += d.Q.lazyProduct(wk.x);
      if (k < n_) {
        if (!wk.S_zero) rx.noalias() += d.S.transpose().lazyProduct(wk.u);
        wk.A.tmul_add(w(k + 1).pi, rx);
      }
      stat = std::max(stat, inf_norm(rx));
      wk.rz.head<kNx>() = rx;
    }
    z << wk.x, wk.u;
    feas = std::max(feas, inf_norm(wk.has_lb.cwiseProduct(z - wk.lb - wk.sl)));
    feas = std::max(feas, inf_norm(wk.has_ub.cwiseProduct(wk.ub - z - wk.su)));
    comp += wk.sl.cwiseProduct(wk.ll).dot(wk.has_lb) + wk.su.cwiseProduct(wk.lu).dot(wk.has_ub);
  }
  summary_.res_stationarity = stat;
  summary_.res_feasibility = feas;
  summary_.res_complementarity = n_bounds_ > 0 ? comp / n_bounds_ : 0.0;
}

void RiccatiIpm::shift_warm_start() {
  for (int k = 0; k < n_; ++k) {
    Work& wk = w(k);
    const Work& wn = w(k + 1);
    wk.ll.head<kNx>() = wn.ll.head<kNx>();
    wk.lu.head<kNx>() = wn.lu.head<kNx>();
    if (k + 1 < n_) {
      wk.ll.tail<kNu>() = wn.ll.tail<kNu>();
      wk.lu.tail<kNu>() = wn.lu.tail<kNu>();
    }
  }
}

double RiccatiIpm::bound_violation() const {
  double viol = 0.0;
  StageVector z;
  for (int k = 0; k <= n_; ++k) {
    const Work& wk = w(k);
    z << wk.x, wk.u;
    viol = std::max(viol, (wk.has_lb.cwiseProduct(wk.lb - z)).maxCoeff());
    viol = std::max(viol, (wk.has_ub.cwiseProduct(z - wk.ub)).maxCoeff());
  }
  return viol;
}

QpStatus RiccatiIpm::finish(QpStatus s) {
  bool finite = true;
  for (int k = 0; k <= n_; ++k) finite = finite && w(k).ll.allFinite() && w(k).lu.allFinite();
  summary_.bound_violation = bound_violation();
  warm_valid_ = finite && s != QpStatus::kNumericalFailure;
  return summary_.status = s;
}

QpStatus RiccatiIpm::solve() {
  summary_ = QpSummary{};
  analyze();
  initialize();
  compute_residuals();
  bool exact = true;  // residuals recomputed from the data (not propagated)
  for (int it = 0;; ++it) {
    summary_.iterations = it;
    const bool finite = std::isfinite(summary_.res_stationarity) &&
                        std::isfinite(summary_.res_feasibility) &&
                        std::isfinite(summary_.res_complementarity);
    if (!finite) return finish(QpStatus::kNumericalFailure);
    const bool converged = summary_.res_stationarity <= opt_.tol_stationarity &&
                           summary_.res_feasibility <= opt_.tol_feasibility &&
                           summary_.res_complementarity <= opt_.tol_complementarity;
    if (converged && !exact) {
      // Confirm with residuals computed from scratch; go on if they disagree.
      compute_residuals();
      exact = true;
      --it;
      continue;
    }
    if (converged) return finish(QpStatus::kSolved);
    if (opt_.early_stop_iterations > 0 && it >= opt_.early_stop_iterations &&
        bound_violation() <= opt_.early_stop_violation) {
      // No recomputation: an early stop claims no convergence, and the
      // propagated residuals are those of the linear KKT rows (see below).
      return finish(QpStatus::kMaxIterations);
    }
    if (it >= opt_.max_iterations) {
      if (!exact) compute_residuals();
      return finish(QpStatus::kMaxIterations);
    }
    if (!factorize()) return finish(QpStatus::kNumericalFailure);
    const double mu = summary_.res_complementarity;
    double alpha = 1.0;
    if (n_bounds_ > 0) {
      // Predictor (affine scaling) step, then the centred corrector.
      double mu_aff = 0.0;
      build_gradient(0.0, false);
      solve_vectors(false);  // the predictor needs no dynamics multipliers
      step_length(&mu_aff, true);
      const double ratio = mu > 0 ? std::min(1.0, mu_aff / mu) : 0.0;
      const double sigma = ratio * ratio * ratio;
      build_gradient(sigma * mu, true);
      solve_vectors(true);
      alpha = std::min(1.0, opt_.fraction_to_boundary * step_length(nullptr, false));
    } else {
      build_gradient(0.0, false);
      solve_vectors(true);
      for (int k = 0; k <= n_; ++k) {
        w(k).dsl_aff.setZero();
        w(k).dsu_aff.setZero();
        w(k).dll_aff.setZero();
        w(k).dlu_aff.setZero();
      }
    }
    // The Newton step solves the linearised KKT system exactly, and its
    // stationarity and bound rows are linear: after a step of length alpha
    // those residuals are (1 - alpha) times the old ones. They are propagated
    // that way (saving the dense residual products); complementarity is
    // recomputed, and convergence is confirmed from scratch above.
    const double shrink = 1.0 - alpha;
    double comp = 0.0;
    for (int k = 0; k <= n_; ++k) {
      Work& wk = w(k);
      wk.x += alpha * wk.x_new;
      wk.u += alpha * wk.u_new;
      wk.pi += alpha * wk.pi_new;
      wk.sl += alpha * wk.dsl_aff;
      wk.su += alpha * wk.dsu_aff;
      wk.ll += alpha * wk.dll_aff;
      wk.lu += alpha * wk.dlu_aff;
      wk.rz *= shrink;
      comp += wk.sl.cwiseProduct(wk.ll).dot(wk.has_lb) + wk.su.cwiseProduct(wk.lu).dot(wk.has_ub);
    }
    summary_.res_stationarity *= shrink;
    summary_.res_feasibility *= shrink;
    summary_.res_complementarity = n_bounds_ > 0 ? comp / n_bounds_ : 0.0;
    exact = false;
  }
}

}  // namespace amflow::wbmpc
