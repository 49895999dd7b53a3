// Repeated SQP-RTI iterations on a fixed x0 converge to the solution of the
// same OCP computed independently by Ceres (single shooting over the
// controls with bounds, RK4 rollout, original FK, numeric derivatives).
#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include <cstdio>

#include <cmath>
#include <limits>

#include "amflow/math/rotation.hpp"
#include "amflow/wbmpc/whole_body_mpc.hpp"

namespace {

using namespace amflow::wbmpc;
namespace math = amflow::math;

StateVector rk4_step(const ModelParameters& p, const StateVector& x, const ControlVector& u,
                     double dt) {
  StateVector y = x;
  const int substeps = 20;
  const double h = dt / substeps;
  for (int i = 0; i < substeps; ++i) {
    const StateVector k1 = continuous_dynamics(p, y, u);
    const StateVector k2 = continuous_dynamics(p, y + 0.5 * h * k1, u);
    const StateVector k3 = continuous_dynamics(p, y + 0.5 * h * k2, u);
    const StateVector k4 = continuous_dynamics(p, y + h * k3, u);
    y += h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  return y;
}

/// All residuals of the OCP, scaled by sqrt(weight) so that Ceres' 1/2 ||r||^2
/// is half the paper's cost.
struct OcpResiduals {
  const Options* opt;
  StateVector x0;
  ControlVector u_prev, u_hover;
  std::vector<Eigen::Vector3d> p_ref;
  std::vector<Eigen::Matrix3d> R_ref;

  static int count(int N) { return N * (6 + 3 + 3 + 3 + 4 + 10 + 10) + (6 + 3 + 3 + 3 + 4); }

  bool operator()(double const* const* params, double* res) const {
    const int N = opt->horizon;
    StateVector x = x0;
    int r = 0;
    auto put = [&](double w, double v) { res[r++] = std::sqrt(w) * v; };
    for (int k = 0; k <= N; ++k) {
      const StateWeights& W = k < N ? opt->stage : opt->terminal;
      const double q[4] = {x(12), x(13), x(14), x(15)};
      const Eigen::Isometry3d T =
          amflow::arm::whole_body_fk(amflow::arm::default_arm(), x.segment<3>(0), x.segment<3>(6), q);
      const Eigen::Vector3d ep = T.translation() - p_ref[k];
      const Eigen::Vector3d er = math::so3_log(R_ref[k].transpose() * T.linear());
      const double yaw_d = math::rotation_to_euler_zyx(R_ref[k]).z();
      for (int i = 0; i < 3; ++i) put(W.ee_position(i), ep(i));
      for (int i = 0; i < 3; ++i) put(W.ee_orientation(i), er(i));
      for (int i = 0; i < 3; ++i) put(W.velocity(i), x(3 + i));
      for (int i = 0; i < 3; ++i)
        put(W.attitude(i), math::wrap_angle(x(6 + i) - (i == 2 ? yaw_d : 0.0)));
      for (int i = 0; i < 3; ++i) put(W.angular_velocity(i), x(9 + i));
      for (int i = 0; i < 4; ++i) put(W.joints(i), x(12 + i) - opt->q_nominal(i));
      if (k == N) break;
      const Eigen::Map<const ControlVector> u(params[k]);
      const ControlVector ub = k == 0 ? u_prev : ControlVector(Eigen::Map<const ControlVector>(params[k - 1]));
      for (int i = 0; i < kNu; ++i) put(opt->control_weight(i), u(i) - u_hover(i));
      for (int i = 0; i < kNu; ++i) put(opt->control_rate_weight(i), u(i) - ub(i));
      x = rk4_step(opt->model, x, u, opt->dt);
    }
    return true;
  }
};

TEST(WbmpcRti, FixedX0IterationsConvergeToCeresSolution) {
  Options opt = Options::with_default_bounds();
  opt.horizon = 10;
  opt.dt = 0.05;
  // Tight horizontal force and torque limits so that control bounds are active;
  // states are unbounded here because single shooting cannot bound them.
  opt.u_lower.segment<3>(kIdxF) << -1.5, -1.5, -3.0;
  opt.u_upper.segment<3>(kIdxF) << 1.5, 1.5, 3.0;
  opt.u_lower.segment<3>(kIdxTau).setConstant(-0.1);
  opt.u_upper.segment<3>(kIdxTau).setConstant(0.1);
  opt.x_lower.setConstant(-1e30);
  opt.x_upper.setConstant(1e30);
  // Moderate weights: a well-conditioned OCP on which both Gauss-Newton
  // solvers converge to many digits in a few dozen iterations.
  for (StateWeights* w : {&opt.stage, &opt.terminal}) {
    w->ee_position.setConstant(50.0);
    w->ee_orientation.setConstant(2.0);
  }
  opt.control_weight << 0.1, 0.1, 0.1, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0;
  opt.control_rate_weight.setConstant(0.05);
  WholeBodyMpc mpc(opt);

  StateVector x0 = StateVector::Zero();
  x0.segment<3>(kIdxP) << 0.1, -0.2, 1.2;
  x0.segment<3>(kIdxV) << 0.3, 0.0, -0.1;
  x0.segment<3>(kIdxEta) << 0.05, -0.03, 0.2;
  x0.segment<kNq>(kIdxQ) = opt.q_nominal;
  mpc.initialize(x0);
  OcpResiduals res{&opt, x0, mpc.hover_control(), mpc.hover_control(), {}, {}};
  for (int k = 0; k <= opt.horizon; ++k) {
    // EE target ~0.15 m from where it starts, moving up, pitched and yawed.
    // (Full-step RTI has no globalisation: from much farther away the fixed-x0
    // iteration can cycle instead of converging, as plain SQP-RTI does.)
    const Eigen::Vector3d p(0.97, 0.03, 1.05 + 0.01 * k);
    const Eigen::Matrix3d R = math::euler_zyx_to_rotation({0.0, 0.1, 0.25});
    mpc.set_reference(k, p, R);
    res.p_ref.push_back(p);
    res.R_ref.push_back(R);
  }
  for (int it = 0; it < 40; ++it) {
    mpc.prepare();
    mpc.feedback(x0);
    ASSERT_EQ(mpc.summary().status, MpcStatus::kOk) << mpc.summary().brief_report();
  }
  const double cost_rti = mpc.current_cost();
  // One more iteration must not move: a fixed point.
  const ControlVector u0_before = mpc.u(0);
  mpc.prepare();
  EXPECT_NEAR(mpc.summary().cost, cost_rti, 1e-9 * cost_rti);
  mpc.feedback(x0);
  EXPECT_LT((mpc.u(0) - u0_before).lpNorm<Eigen::Infinity>(), 1e-8);

  // Ceres, from hover.
  std::vector<std::vector<double>> u(static_cast<std::size_t>(opt.horizon));
  ceres::Problem problem;
  auto* cost = new ceres::DynamicNumericDiffCostFunction<OcpResiduals, ceres::CENTRAL>(
      new OcpResiduals(res));
  std::vector<double*> blocks;
  for (auto& uk : u) {
    uk.assign(mpc.hover_control().data(), mpc.hover_control().data() + kNu);
    cost->AddParameterBlock(kNu);
    blocks.push_back(uk.data());
  }
  cost->SetNumResiduals(OcpResiduals::count(opt.horizon));
  problem.AddResidualBlock(cost, nullptr, blocks);
  for (auto* b : blocks) {
    for (int i = 0; i < kNu; ++i) {
      problem.SetParameterLowerBound(b, i, opt.u_lower(i));
      problem.SetParameterUpperBound(b, i, opt.u_upper(i));
    }
  }
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = 500;
  so.function_tolerance = 1e-15;
  so.gradient_tolerance = 1e-13;
  so.parameter_tolerance = 1e-13;
  ceres::Solver::Summary summary;
  // Ceres projects LM steps onto the bounds, which stalls (linear, slow
  // progress) once bounds are active. So: (1) the bounded solve identifies
  // the active set, (2) those coordinates are held at their bounds and the
  // rest is solved to full accuracy, (3) repeat until the set settles.
  ceres::Solve(so, &problem, &summary);
  for (int pass = 0; pass < 5; ++pass) {
    int changed = 0;
    for (std::size_t k = 0; k < blocks.size(); ++k) {
      std::vector<int> fixed;
      for (int i = 0; i < kNu; ++i) {
        if (blocks[k][i] <= opt.u_lower(i) || blocks[k][i] >= opt.u_upper(i)) fixed.push_back(i);
      }
      changed += static_cast<int>(fixed.size());
      if (fixed.empty()) {
        problem.SetManifold(blocks[k], nullptr);
      } else {
        problem.SetManifold(blocks[k], new ceres::SubsetManifold(kNu, fixed));
      }
    }
    ceres::Solve(so, &problem, &summary);
    (void)changed;
  }
  ASSERT_TRUE(summary.IsSolutionUsable()) << summary.BriefReport();
  const double cost_ceres = 2.0 * summary.final_cost;

  EXPECT_NEAR(cost_rti, cost_ceres, 1e-6 * cost_ceres) << summary.BriefReport();
  const Eigen::Map<const ControlVector> u0_ceres(u[0].data());
  EXPECT_LT((mpc.u(0) - u0_ceres).lpNorm<Eigen::Infinity>(), 1e-4)
      << "rti   " << mpc.u(0).transpose() << "\nceres " << u0_ceres.transpose();
  // Some control bounds must be active for the comparison to cover them.
  int active = 0;
  for (int k = 0; k < opt.horizon; ++k) {
    for (int i = 0; i < kNu; ++i) {
      active += std::abs(mpc.u(k)(i) - opt.u_lower(i)) < 1e-6 ||
                std::abs(mpc.u(k)(i) - opt.u_upper(i)) < 1e-6;
    }
  }
  EXPECT_GT(active, 0);
}

TEST(WbmpcRti, NonFiniteMeasurementFallsBackWithoutNaN) {
  Options opt = Options::with_default_bounds();
  opt.horizon = 8;
  WholeBodyMpc mpc(opt);
  StateVector x0 = StateVector::Zero();
  x0.segment<kNq>(kIdxQ) = opt.q_nominal;
  mpc.initialize(x0);
  for (int k = 0; k <= opt.horizon; ++k) {
    mpc.set_reference_euler(k, Eigen::Vector3d(0.9, 0, -0.1), Eigen::Vector3d::Zero());
  }
  mpc.prepare();
  mpc.feedback(x0);
  ASSERT_EQ(mpc.summary().status, MpcStatus::kOk);
  const ControlVector planned_next = mpc.u(1);
  mpc.advance();
  StateVector bad = x0;
  bad(4) = NAN;
  mpc.prepare();
  const ControlVector u = mpc.feedback(bad);
  EXPECT_TRUE(u.allFinite());
  EXPECT_EQ(mpc.summary().status, MpcStatus::kFallbackShifted);
  EXPECT_EQ(mpc.summary().fallback_count, 1);
  EXPECT_LT((u - planned_next.cwiseMax(opt.u_lower).cwiseMin(opt.u_upper)).norm(), 1e-12);
  // Keep failing: the shifted plan runs out and the controller goes to hover.
  for (int i = 0; i < opt.horizon + 1; ++i) {
    mpc.advance();
    mpc.prepare();
    EXPECT_TRUE(mpc.feedback(bad).allFinite());
  }
  EXPECT_EQ(mpc.summary().status, MpcStatus::kFallbackHover);
  EXPECT_LT((mpc.feedback(bad) - mpc.hover_control()).norm(), 1e-12);
  // A good measurement recovers.
  mpc.advance();
  mpc.prepare();
  mpc.feedback(x0);
  EXPECT_EQ(mpc.summary().status, MpcStatus::kOk);
  EXPECT_EQ(mpc.summary().consecutive_failures, 0);
}

}  // namespace

namespace {

void closed_loop_to_static_target(bool converged_qp) {
  using namespace amflow::wbmpc;
  Options opt = Options::with_default_bounds();
  opt.horizon = 20;
  if (converged_qp) {
    opt.qp.early_stop_iterations = 0;
    opt.qp.warm_start = false;
    opt.qp.max_iterations = 30;
  }
  WholeBodyMpc mpc(opt);
  StateVector x = StateVector::Zero();
  x.segment<3>(kIdxP) << 0.0, 0.0, 1.2;
  x.segment<kNq>(kIdxQ) = opt.q_nominal;
  mpc.initialize(x);
  const Eigen::Vector3d target(1.2, 0.3, 1.4);
  const Eigen::Vector3d target_euler(0.0, 0.0, 0.4);
  for (int k = 0; k <= opt.horizon; ++k) mpc.set_reference_euler(k, target, target_euler);
  for (int step = 0; step < 100; ++step) {  // 5 s
    mpc.prepare();
    const ControlVector u = mpc.feedback(x);
    ASSERT_EQ(mpc.summary().status, MpcStatus::kOk) << mpc.summary().brief_report();
    ASSERT_TRUE((u.array() >= opt.u_lower.array() - 1e-9).all());
    ASSERT_TRUE((u.array() <= opt.u_upper.array() + 1e-9).all());
    mpc.advance();
    x = mpc.model().step(x, u);
  }
  const double q[4] = {x(12), x(13), x(14), x(15)};
  const Eigen::Isometry3d T = amflow::arm::whole_body_fk(
      amflow::arm::default_arm(), x.segment<3>(kIdxP), x.segment<3>(kIdxEta), q);
  const Eigen::Matrix3d Rd = math::euler_zyx_to_rotation(target_euler);
  std::printf("[%s QP] EE position error %.3g m, orientation error %.3g rad\n",
              converged_qp ? "converged" : "production", (T.translation() - target).norm(),
              math::so3_log(Rd.transpose() * T.linear()).norm());
  EXPECT_LT((T.translation() - target).norm(), 0.02);
  EXPECT_LT(math::so3_log(Rd.transpose() * T.linear()).norm(), 0.05);
  // Base near level, yaw following the EE yaw, state bounds respected.
  EXPECT_LT(x.segment<2>(kIdxEta).norm(), 0.05);
  EXPECT_LT(std::abs(x(kIdxEta + 2) - 0.4), 0.1);
  EXPECT_TRUE((x.array() >= opt.x_lower.array() - 1e-6).all());
  EXPECT_TRUE((x.array() <= opt.x_upper.array() + 1e-6).all());
}

// Run with the production (early-stopped, warm-started) QP and with a
// converged cold-started one; both must meet the same accuracy.
TEST(WbmpcRti, ClosedLoopBringsTheEeToAStaticTarget) {
  for (const bool converged_qp : {false, true}) {
    SCOPED_TRACE(converged_qp ? "converged QP" : "production QP");
    closed_loop_to_static_target(converged_qp);
  }
}


}  // namespace

namespace {

TEST(WbmpcRti, InfeasibleQpFallsBackToShiftedPlanThenHover) {
  using namespace amflow::wbmpc;
  Options opt = Options::with_default_bounds();  // |v| <= 2 m/s, |f_x| <= 15 N
  opt.horizon = 10;
  opt.qp.max_iterations = 25;
  WholeBodyMpc mpc(opt);
  StateVector x = StateVector::Zero();
  x.segment<kNq>(kIdxQ) = opt.q_nominal;
  mpc.initialize(x);
  for (int k = 0; k <= opt.horizon; ++k) {
    mpc.set_reference_euler(k, Eigen::Vector3d(0.9, 0.0, -0.1), Eigen::Vector3d::Zero());
  }
  mpc.prepare();
  mpc.feedback(x);
  ASSERT_EQ(mpc.summary().status, MpcStatus::kOk);
  mpc.advance();
  // Measured at 6 m/s: no admissible force brings v_1 back under 2 m/s.
  StateVector fast = x;
  fast(kIdxV) = 6.0;
  int failures = 0;
  for (int i = 0; i < opt.horizon + 2; ++i) {
    mpc.prepare();
    const ControlVector u = mpc.feedback(fast);
    EXPECT_TRUE(u.allFinite());
    EXPECT_TRUE((u.array() >= opt.u_lower.array()).all() && (u.array() <= opt.u_upper.array()).all());
    EXPECT_NE(mpc.summary().qp.status, QpStatus::kSolved);
    failures += mpc.summary().status != MpcStatus::kOk;
    if (i == 0) {
      EXPECT_EQ(mpc.summary().status, MpcStatus::kFallbackShifted);
    }
    mpc.advance();
  }
  EXPECT_EQ(failures, opt.horizon + 2);
  EXPECT_EQ(mpc.summary().fallback_count, opt.horizon + 2);
  EXPECT_EQ(mpc.summary().status, MpcStatus::kFallbackHover);
}

}  // namespace
