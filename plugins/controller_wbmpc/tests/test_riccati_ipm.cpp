// The Riccati interior-point QP solver against a dense reference (states
// eliminated, then Eigen LDLT or a plain projected-gradient box QP solver),
// and its KKT conditions checked independently from the problem data.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <random>
#include <vector>

#include "amflow/wbmpc/ocp_qp.hpp"

namespace {

using namespace amflow::wbmpc;
using Eigen::MatrixXd;
using Eigen::VectorXd;

/// A random convex OCP QP: well-conditioned stage Hessians, a small input-rate
/// coupling, mildly unstable dynamics.
void fill_random(RiccatiIpm& qp, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  auto rnd = [&](auto& m, double s) {
    for (int i = 0; i < m.rows(); ++i)
      for (int j = 0; j < m.cols(); ++j) m(i, j) = s * n(rng);
  };
  const int N = qp.horizon();
  for (int k = 0; k <= N; ++k) {
    QpStage& s = qp.stage(k);
    Eigen::Matrix<double, kNz, kNz> L;
    rnd(L, 0.3);
    Eigen::Matrix<double, kNz, kNz> H = L * L.transpose();
    H.diagonal().array() += 1.0;
    s.Q = H.topLeftCorner<kNx, kNx>();
    s.S = H.bottomLeftCorner<kNu, kNx>();
    s.R = H.bottomRightCorner<kNu, kNu>();
    s.R.diagonal().array() += 0.5;  // room for the coupling below
    s.C.setZero();
    if (k >= 1) {
      rnd(s.C, 0.03);  // dense, so the solver's general coupling path is covered
      s.C.diagonal().array() -= 0.25;
    }
    rnd(s.q, 1.0);
    rnd(s.r, 1.0);
    rnd(s.A, 0.1);
    s.A.diagonal().array() += 1.0;
    rnd(s.B, 0.3);
    rnd(s.b, 0.1);
  }
  StateVector x0;
  rnd(x0, 1.0);
  qp.set_initial_state(x0);
}

/// Condensed dense problem in U = [u_0; ...; u_{N-1}]: cost 1/2 U^T H U + g^T U.
/// X = T x0 + E U + e gives all states; built straight from the definitions.
struct Dense {
  MatrixXd H, Ex;  // Ex: states (16 (N+1)) as affine function of U
  VectorXd g, ex;
};

Dense condense(const RiccatiIpm& qp, const StateVector& x0) {
  const int N = qp.horizon();
  const int nU = N * kNu, nX = (N + 1) * kNx;
  Dense d;
  d.Ex = MatrixXd::Zero(nX, nU);
  d.ex = VectorXd::Zero(nX);
  d.ex.head(kNx) = x0;
  for (int k = 0; k < N; ++k) {
    const QpStage& s = qp.stage(k);
    d.Ex.middleRows((k + 1) * kNx, kNx) = s.A * d.Ex.middleRows(k * kNx, kNx);
    d.Ex.block((k + 1) * kNx, k * kNu, kNx, kNu) += s.B;
    d.ex.segment((k + 1) * kNx, kNx) = s.A * d.ex.segment(k * kNx, kNx) + s.b;
  }
  // Full Hessian over w = [X; U].
  const int nw = nX + nU;
  MatrixXd Hw = MatrixXd::Zero(nw, nw);
  VectorXd hw = VectorXd::Zero(nw);
  for (int k = 0; k <= N; ++k) {
    const QpStage& s = qp.stage(k);
    Hw.block(k * kNx, k * kNx, kNx, kNx) += s.Q;
    hw.segment(k * kNx, kNx) += s.q;
    if (k < N) {
      const int iu = nX + k * kNu;
      Hw.block(iu, iu, kNu, kNu) += s.R;
      Hw.block(iu, k * kNx, kNu, kNx) += s.S;
      Hw.block(k * kNx, iu, kNx, kNu) += s.S.transpose();
      hw.segment(iu, kNu) += s.r;
      if (k >= 1) {
        Hw.block(iu, iu - kNu, kNu, kNu) += s.C;
        Hw.block(iu - kNu, iu, kNu, kNu) += s.C.transpose();
      }
    }
  }
  MatrixXd E = MatrixXd::Zero(nw, nU);
  E.topRows(nX) = d.Ex;
  E.bottomRows(nU).setIdentity();
  VectorXd e = VectorXd::Zero(nw);
  e.head(nX) = d.ex;
  d.H = E.transpose() * Hw * E;
  d.g = E.transpose() * (Hw * e + hw);
  return d;
}

/// Reference box QP solver: min 1/2 U^T H U + g^T U, lo <= U <= hi (H > 0).
/// Projected gradient identifies the active set, then the free variables are
/// solved exactly with LDLT; repeated until the KKT conditions hold.
VectorXd box_qp_reference(const MatrixXd& H, const VectorXd& g, const VectorXd& lo,
                          const VectorXd& hi) {
  const double L = Eigen::SelfAdjointEigenSolver<MatrixXd>(H).eigenvalues().maxCoeff();
  const int n = static_cast<int>(g.size());
  VectorXd U = VectorXd::Zero(n).cwiseMax(lo).cwiseMin(hi);
  for (int round = 0; round < 50; ++round) {
    for (int it = 0; it < 20000; ++it) U = (U - (H * U + g) / L).cwiseMax(lo).cwiseMin(hi);
    // Polish on the active set of the projected-gradient iterate.
    std::vector<int> free;
    for (int i = 0; i < n; ++i)
      if (U(i) > lo(i) && U(i) < hi(i)) free.push_back(i);
    const int nf = static_cast<int>(free.size());
    MatrixXd Hff(nf, nf);
    VectorXd rhs(nf);
    for (int a = 0; a < nf; ++a) {
      rhs(a) = -g(free[a]);
      for (int j = 0; j < n; ++j)
        if (std::find(free.begin(), free.end(), j) == free.end()) rhs(a) -= H(free[a], j) * U(j);
      for (int b = 0; b < nf; ++b) Hff(a, b) = H(free[a], free[b]);
    }
    const VectorXd Uf = Hff.ldlt().solve(rhs);
    VectorXd V = U;
    for (int a = 0; a < nf; ++a) V(free[a]) = Uf(a);
    // KKT: feasible, and the gradient points out of the box on active bounds.
    const VectorXd grad = H * V + g;
    bool kkt = true;
    for (int i = 0; i < n; ++i) {
      if (V(i) < lo(i) - 1e-12 || V(i) > hi(i) + 1e-12) kkt = false;
      const bool at_lo = V(i) <= lo(i), at_hi = V(i) >= hi(i);
      if (!at_lo && !at_hi && std::abs(grad(i)) > 1e-9) kkt = false;
      if (at_lo && grad(i) < -1e-9) kkt = false;
      if (at_hi && grad(i) > 1e-9) kkt = false;
    }
    if (kkt) return V;
  }
  ADD_FAILURE() << "reference box QP did not reach a KKT point";
  return U;
}

VectorXd stacked_u(const RiccatiIpm& qp) {
  VectorXd U(qp.horizon() * kNu);
  for (int k = 0; k < qp.horizon(); ++k) U.segment(k * kNu, kNu) = qp.u(k);
  return U;
}

TEST(WbmpcRiccatiIpm, UnconstrainedMatchesDenseLdlt) {
  for (int N : {1, 3, 7}) {
    RiccatiIpm qp(N);
    fill_random(qp, 11 + N);
    StateVector x0 = StateVector::LinSpaced(-0.5, 0.7);
    qp.set_initial_state(x0);
    ASSERT_EQ(qp.solve(), QpStatus::kSolved);
    const Dense d = condense(qp, x0);
    const VectorXd U = d.H.ldlt().solve(-d.g);
    EXPECT_LT((stacked_u(qp) - U).lpNorm<Eigen::Infinity>(), 1e-8) << "N = " << N;
    const VectorXd X = d.Ex * U + d.ex;
    for (int k = 0; k <= N; ++k)
      EXPECT_LT((qp.x(k) - X.segment(k * kNx, kNx)).lpNorm<Eigen::Infinity>(), 1e-8);
  }
}

TEST(WbmpcRiccatiIpm, InputBoxMatchesDenseProjectedGradient) {
  const int N = 4;
  RiccatiIpm qp(N);
  fill_random(qp, 5);
  StateVector x0 = StateVector::LinSpaced(1.0, -1.0);
  qp.set_initial_state(x0);
  for (int k = 0; k < N; ++k) {
    qp.stage(k).u_lower.setConstant(-0.3);
    qp.stage(k).u_upper.setConstant(0.25);
  }
  // Tight tolerances: a weakly active bound (zero multiplier) converges only
  // like sqrt(mu) in an interior-point method.
  qp.options().tol_complementarity = 1e-13;
  qp.options().tol_stationarity = 1e-11;
  qp.options().max_iterations = 60;
  ASSERT_EQ(qp.solve(), QpStatus::kSolved) << qp.summary().iterations;
  const Dense d = condense(qp, x0);
  const VectorXd lo = VectorXd::Constant(N * kNu, -0.3), hi = VectorXd::Constant(N * kNu, 0.25);
  const VectorXd U = box_qp_reference(d.H, d.g, lo, hi);
  // The reference must really be constrained for this test to mean anything.
  const VectorXd U_free = d.H.ldlt().solve(-d.g);
  ASSERT_GT((U_free - U).lpNorm<Eigen::Infinity>(), 1e-2);
  int active = 0;
  for (int i = 0; i < U.size(); ++i) active += (U(i) <= -0.3 + 1e-9 || U(i) >= 0.25 - 1e-9);
  EXPECT_GT(active, 3);
  EXPECT_LT((stacked_u(qp) - U).lpNorm<Eigen::Infinity>(), 1e-7);
}

TEST(WbmpcRiccatiIpm, KktConditionsHoldWithStateAndInputBounds) {
  const int N = 6;
  RiccatiIpm qp(N);
  fill_random(qp, 23);
  for (int k = 0; k <= N; ++k) {
    QpStage& s = qp.stage(k);
    s.x_lower.setConstant(-0.3);
    s.x_upper.setConstant(0.3);
    s.x_lower(3) = -QpStage::kInf;  // one unbounded component
    s.u_lower.setConstant(-0.4);
    s.u_upper.setConstant(0.4);
  }
  StateVector x0 = StateVector::Constant(0.1);
  qp.set_initial_state(x0);
  ASSERT_EQ(qp.solve(), QpStatus::kSolved);
  int active = 0;
  double stat = 0, comp = 0, feas = 0, dual = 0;
  for (int k = 0; k <= N; ++k) {
    const QpStage& s = qp.stage(k);
    StageVector z, lb, ub;
    z << qp.x(k), (k < N ? qp.u(k) : ControlVector::Zero());
    lb << s.x_lower, s.u_lower;
    ub << s.x_upper, s.u_upper;
    const StageVector ll = qp.lambda_lower(k), lu = qp.lambda_upper(k);
    // Stationarity of the Lagrangian, written from the QP definition.
    if (k < N) {
      ControlVector g = s.R * qp.u(k) + s.S * qp.x(k) + s.r +
                        s.B.transpose() * qp.pi(k + 1) - ll.tail<kNu>() + lu.tail<kNu>();
      if (k >= 1) g += s.C * qp.u(k - 1);
      if (k + 1 < N) g += qp.stage(k + 1).C.transpose() * qp.u(k + 1);
      stat = std::max(stat, g.lpNorm<Eigen::Infinity>());
      feas = std::max(feas, (qp.x(k + 1) - s.A * qp.x(k) - s.B * qp.u(k) - s.b)
                                .lpNorm<Eigen::Infinity>());
    }
    if (k >= 1) {
      StateVector g = s.Q * qp.x(k) + s.q - qp.pi(k) - ll.head<kNx>() + lu.head<kNx>();
      if (k < N) g += s.S.transpose() * qp.u(k) + s.A.transpose() * qp.pi(k + 1);
      stat = std::max(stat, g.lpNorm<Eigen::Infinity>());
    } else {
      feas = std::max(feas, (qp.x(0) - x0).lpNorm<Eigen::Infinity>());
    }
    for (int i = 0; i < kNz; ++i) {
      const bool exists = i < kNx ? k >= 1 : k < N;
      if (!exists) continue;
      const bool has_l = lb(i) > -1e20, has_u = ub(i) < 1e20;
      dual = std::min({dual, ll(i), lu(i)});
      if (has_l) {
        feas = std::max(feas, lb(i) - z(i));
        comp = std::max(comp, std::abs(ll(i) * (z(i) - lb(i))));
        active += z(i) - lb(i) < 1e-6;
      } else {
        EXPECT_EQ(ll(i), 0.0);
      }
      if (has_u) {
        feas = std::max(feas, z(i) - ub(i));
        comp = std::max(comp, std::abs(lu(i) * (ub(i) - z(i))));
        active += ub(i) - z(i) < 1e-6;
      }
    }
  }
  EXPECT_GT(active, 5) << "the test needs active bounds";
  EXPECT_LT(stat, 1e-7);
  EXPECT_LT(feas, 1e-7);
  EXPECT_LT(comp, 1e-6);  // the solver stops on the mean of s*lambda <= 1e-8
  EXPECT_GE(dual, -1e-12);
}

// Warm start as SQP-RTI uses it: the QP is in step form, so after a step the
// next QP is the same problem re-centred at its solution z* (solution z = 0).
// Started from the stored multipliers, the solver needs fewer iterations
// than from the cold start and finds the same solution. Early stop: the
// returned step is within the bounds.
TEST(WbmpcRiccatiIpm, WarmStartAndEarlyStop) {
  const int N = 6;
  auto setup = [&](RiccatiIpm& qp) {
    fill_random(qp, 23);
    for (int k = 0; k <= N; ++k) {
      QpStage& s = qp.stage(k);
      s.x_lower.setConstant(-0.3);
      s.x_upper.setConstant(0.3);
      s.u_lower.setConstant(-0.4);
      s.u_upper.setConstant(0.4);
    }
    qp.set_initial_state(StateVector::Constant(0.1));
  };
  // Shift the variables by the current solution: z = z* + z'.
  auto recentre = [&](RiccatiIpm& qp) {
    std::vector<StateVector> xs(N + 1);
    std::vector<ControlVector> us(N, ControlVector::Zero());
    for (int k = 0; k <= N; ++k) xs[k] = qp.x(k);
    for (int k = 0; k < N; ++k) us[k] = qp.u(k);
    for (int k = 0; k <= N; ++k) {
      QpStage& s = qp.stage(k);
      s.q += s.Q * xs[k];
      if (k < N) {
        s.q += s.S.transpose() * us[k];
        s.r += s.R * us[k] + s.S * xs[k];
        if (k >= 1) s.r += s.C * us[k - 1];
        if (k + 1 < N) s.r += qp.stage(k + 1).C.transpose() * us[k + 1];
        s.b += s.A * xs[k] + s.B * us[k] - xs[k + 1];
        s.u_lower -= us[k];
        s.u_upper -= us[k];
      }
      s.x_lower -= xs[k];
      s.x_upper -= xs[k];
    }
    qp.set_initial_state(StateVector::Zero());
  };
  RiccatiIpm cold(N), warm(N);
  warm.options().warm_start = true;
  setup(cold);
  setup(warm);
  ASSERT_EQ(cold.solve(), QpStatus::kSolved);
  ASSERT_EQ(warm.solve(), QpStatus::kSolved);  // nothing stored yet: a cold start
  EXPECT_EQ(warm.summary().iterations, cold.summary().iterations);
  recentre(cold);
  recentre(warm);
  ASSERT_EQ(cold.solve(), QpStatus::kSolved);
  ASSERT_EQ(warm.solve(), QpStatus::kSolved);
  EXPECT_LT(warm.summary().iterations, cold.summary().iterations);
  for (int k = 0; k < N; ++k) {
    EXPECT_LT(warm.u(k).lpNorm<Eigen::Infinity>(), 1e-4);
    EXPECT_LT(cold.u(k).lpNorm<Eigen::Infinity>(), 1e-4);
  }
  // After reset_warm_start() the next solve is cold again.
  warm.reset_warm_start();
  ASSERT_EQ(warm.solve(), QpStatus::kSolved);
  EXPECT_EQ(warm.summary().iterations, cold.summary().iterations);

  RiccatiIpm full(N), early(N);
  early.options().early_stop_iterations = 2;
  setup(full);
  setup(early);
  ASSERT_EQ(full.solve(), QpStatus::kSolved);
  EXPECT_EQ(early.solve(), QpStatus::kMaxIterations);
  EXPECT_GE(early.summary().iterations, 2);
  EXPECT_LT(early.summary().iterations, full.summary().iterations);
  EXPECT_LE(early.summary().bound_violation, early.options().early_stop_violation);
  for (int k = 0; k < N; ++k) {
    EXPECT_TRUE((early.u(k).array() >= -0.4 - 1e-5).all() && (early.u(k).array() <= 0.4 + 1e-5).all());
  }
}

TEST(WbmpcRiccatiIpm, InfeasibleBoundsDoNotReturnSolved) {
  RiccatiIpm qp(3);
  fill_random(qp, 2);
  // x_1 is fixed by x_0 and u_0; a box on u_0 and an incompatible box on x_1.
  qp.stage(0).u_lower.setConstant(-1e-3);
  qp.stage(0).u_upper.setConstant(1e-3);
  qp.stage(0).b.setConstant(10.0);
  qp.stage(1).x_upper.setConstant(-10.0);
  EXPECT_NE(qp.solve(), QpStatus::kSolved);
}

}  // namespace
