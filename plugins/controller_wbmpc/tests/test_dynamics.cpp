// The exact discretisation against an independent RK4 integration of the
// continuous model, and its Jacobians against central finite differences.
#include <gtest/gtest.h>

#include <random>

#include "amflow/wbmpc/model.hpp"

namespace {

using namespace amflow::wbmpc;

StateVector rk4(const ModelParameters& p, const StateVector& x0, const ControlVector& u, double dt,
                int substeps) {
  StateVector x = x0;
  const double h = dt / substeps;
  for (int i = 0; i < substeps; ++i) {
    const StateVector k1 = continuous_dynamics(p, x, u);
    const StateVector k2 = continuous_dynamics(p, x + 0.5 * h * k1, u);
    const StateVector k3 = continuous_dynamics(p, x + 0.5 * h * k2, u);
    const StateVector k4 = continuous_dynamics(p, x + h * k3, u);
    x += h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  return x;
}

TEST(WbmpcDynamics, ExactDiscretisationMatchesFineRk4) {
  ModelParameters p;
  p.mass = 4.3;
  p.inertia = {0.07, 0.11, 0.19};
  p.k_q = 12.5;
  const double dt = 0.05;
  const DiscreteModel m = DiscreteModel::exact(p, dt);
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int s = 0; s < 10; ++s) {
    StateVector x;
    ControlVector u;
    for (int i = 0; i < kNx; ++i) x(i) = n(rng);
    for (int i = 0; i < kNu; ++i) u(i) = 5 * n(rng);
    const StateVector ref = rk4(p, x, u, dt, 200);
    EXPECT_LT((m.step(x, u) - ref).lpNorm<Eigen::Infinity>(), 1e-10);
  }
}

TEST(WbmpcDynamics, JacobiansMatchFiniteDifferencesOfRk4) {
  ModelParameters p;
  const double dt = 0.04;
  const DiscreteModel m = DiscreteModel::exact(p, dt);
  StateVector x = StateVector::LinSpaced(-1.0, 1.0);
  ControlVector u = ControlVector::LinSpaced(2.0, -2.0);
  const double h = 1e-5;
  for (int j = 0; j < kNx; ++j) {
    StateVector xp = x, xm = x;
    xp(j) += h;
    xm(j) -= h;
    const StateVector col = (rk4(p, xp, u, dt, 100) - rk4(p, xm, u, dt, 100)) / (2 * h);
    EXPECT_LT((m.A.col(j) - col).lpNorm<Eigen::Infinity>(), 1e-8) << "A column " << j;
  }
  for (int j = 0; j < kNu; ++j) {
    ControlVector up = u, um = u;
    up(j) += h;
    um(j) -= h;
    const StateVector col = (rk4(p, x, up, dt, 100) - rk4(p, x, um, dt, 100)) / (2 * h);
    EXPECT_LT((m.B.col(j) - col).lpNorm<Eigen::Infinity>(), 1e-8) << "B column " << j;
  }
}

}  // namespace
