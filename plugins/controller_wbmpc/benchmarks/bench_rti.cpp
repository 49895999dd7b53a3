// One SQP-RTI cycle (prepare + feedback + advance) of the whole-body MPC in
// closed loop on a realistic EE tracking task with active bounds.
//
// Reports per-iteration median and p99 (manual percentiles over all timed
// iterations), heap allocations per iteration (global operator new is
// counted while a cycle runs: target 0), mean QP iterations and the fraction
// of cycles with at least one active bound.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>

#include "alloc_counter.hpp"
#include "amflow/wbmpc/whole_body_mpc.hpp"

namespace {

using namespace amflow::wbmpc;

/// EE reference at time t (s): a 0.15 m circle in the y-z plane in front of
/// the vehicle at about 1.3 m height, tool level, yaw swinging +-0.3 rad.
void reference_at(double t, Eigen::Vector3d* p, Eigen::Vector3d* eta) {
  const double w = 2.0 * M_PI / 4.0;
  *p = Eigen::Vector3d(0.85, 0.15 * std::sin(w * t), 1.0 + 0.15 * std::cos(w * t));
  *eta = Eigen::Vector3d(0.0, 0.0, 0.3 * std::sin(0.5 * w * t));
}

void BM_RtiIteration(benchmark::State& state) {
  if (!amflow::test::AllocCounter::self_test()) {
    state.SkipWithError("the allocation counter does not count: allocs_per_iter would lie");
    return;
  }
  Options opt = Options::with_default_bounds();
  opt.horizon = static_cast<int>(state.range(0));
  // Tighter than the defaults so that bounds are active along the way.
  opt.x_lower.segment<2>(kIdxEta).setConstant(-0.08);
  opt.x_upper.segment<2>(kIdxEta).setConstant(0.08);
  opt.u_lower.segment<3>(kIdxF) << -1.2, -1.2, -3.0;
  opt.u_upper.segment<3>(kIdxF) << 1.2, 1.2, 3.0;
  opt.u_lower.segment<3>(kIdxTau).setConstant(-0.2);
  opt.u_upper.segment<3>(kIdxTau).setConstant(0.2);
  // QP tolerance 10^-range(1) (default 1e-6: ample for an RTI step).
  const double tol = std::pow(10.0, -static_cast<double>(state.range(1)));
  opt.qp.tol_stationarity = tol;
  opt.qp.tol_feasibility = tol;
  opt.qp.tol_complementarity = tol;
  if (const char* s0 = std::getenv("WBMPC_BENCH_S0")) opt.qp.initial_slack = std::atof(s0);
  if (const char* v = std::getenv("WBMPC_BENCH_MAXIT")) opt.qp.max_iterations = std::atoi(v);
  if (const char* v = std::getenv("WBMPC_BENCH_WARM")) opt.qp.warm_start = std::atoi(v) != 0;
  if (const char* v = std::getenv("WBMPC_BENCH_FLOOR")) opt.qp.warm_start_floor = std::atof(v);
  if (const char* v = std::getenv("WBMPC_BENCH_EARLY")) opt.qp.early_stop_iterations = std::atoi(v);
  WholeBodyMpc mpc(opt);
  const int N = opt.horizon;

  StateVector x = StateVector::Zero();
  x.segment<3>(kIdxP) << 0.0, 0.0, 1.2;
  x.segment<kNq>(kIdxQ) = opt.q_nominal;
  mpc.initialize(x);
  double t = 0.0;
  auto set_refs = [&] {
    for (int k = 0; k <= N; ++k) {
      Eigen::Vector3d p, eta;
      reference_at(t + k * opt.dt, &p, &eta);
      mpc.set_reference_euler(k, p, eta);
    }
  };
  // Plant: the same LTI model plus a small deterministic disturbance force.
  auto plant_step = [&](const ControlVector& u) {
    ControlVector ud = u;
    ud(kIdxF) += 1.0 * std::sin(1.3 * t);
    ud(kIdxF + 1) += 0.8 * std::cos(0.7 * t);
    x = mpc.model().step(x, ud);
    t += opt.dt;
  };
  auto bounds_active = [&] {
    for (int k = 0; k < N; ++k) {
      const ControlVector& u = mpc.u(k);
      const StateVector& xk = mpc.x(k + 1);
      if (((u - opt.u_lower).array() < 1e-5).any() || ((opt.u_upper - u).array() < 1e-5).any() ||
          ((xk - opt.x_lower).array() < 1e-5).any() || ((opt.x_upper - xk).array() < 1e-5).any())
        return true;
    }
    return false;
  };
  for (int i = 0; i < 100; ++i) {  // settle onto the trajectory
    set_refs();
    mpc.prepare();
    plant_step(mpc.feedback(x));
    mpc.advance();
  }

  std::vector<double> times_us;
  times_us.reserve(1 << 20);
  long allocations = 0, cycles = 0, qp_iterations = 0, active = 0, not_ok = 0;
  // Closed-loop quality: mean NLS cost at the linearisation over the first
  // kCostCycles cycles (a fixed stretch of the trajectory, so runs compare).
  constexpr long kCostCycles = 2000;
  double cost_sum = 0.0;
  long qp_iterations_max = 0, qp_over2 = 0;
  std::vector<double> violations;  // bound violation of each QP step
  violations.reserve(1 << 20);
  for (auto _ : state) {
    set_refs();
    amflow::test::AllocCounter::reset();
    amflow::test::AllocCounter::on();
    const auto t0 = std::chrono::steady_clock::now();
    mpc.prepare();
    const ControlVector& u = mpc.feedback(x);
    const auto t1 = std::chrono::steady_clock::now();
    amflow::test::AllocCounter::off();
    benchmark::DoNotOptimize(u.data());
    qp_iterations += mpc.summary().qp.iterations;
    qp_iterations_max = std::max<long>(qp_iterations_max, mpc.summary().qp.iterations);
    qp_over2 += mpc.summary().qp.iterations > 2;
    if (cycles < kCostCycles) cost_sum += mpc.summary().cost;
    if (violations.size() < violations.capacity())
      violations.push_back(mpc.summary().qp.bound_violation);
    not_ok += mpc.summary().status != MpcStatus::kOk;
    active += bounds_active();  // on the solution, before the shift
    amflow::test::AllocCounter::on();
    const auto t2 = std::chrono::steady_clock::now();
    mpc.advance();  // the shift (warm start) is part of the cycle
    const auto t3 = std::chrono::steady_clock::now();
    amflow::test::AllocCounter::off();
    allocations += amflow::test::AllocCounter::count();
    const double us = std::chrono::duration<double, std::micro>((t1 - t0) + (t3 - t2)).count();
    state.SetIterationTime(us * 1e-6);
    if (times_us.size() < times_us.capacity()) times_us.push_back(us);
    ++cycles;
    plant_step(u);  // u refers to the controller's output, unchanged by advance()
  }
  std::sort(times_us.begin(), times_us.end());
  auto pct = [&](double q) {
    if (times_us.empty()) return 0.0;
    const auto i = static_cast<std::size_t>(q * static_cast<double>(times_us.size() - 1));
    return times_us[i];
  };
  state.counters["median_us"] = pct(0.5);
  state.counters["p99_us"] = pct(0.99);
  state.counters["max_us"] = times_us.empty() ? 0.0 : times_us.back();
  state.counters["allocs_per_iter"] = static_cast<double>(allocations) / std::max(cycles, 1L);
  state.counters["qp_iters_mean"] = static_cast<double>(qp_iterations) / std::max(cycles, 1L);
  state.counters["active_bounds_frac"] = static_cast<double>(active) / std::max(cycles, 1L);
  state.counters["not_ok"] = static_cast<double>(not_ok);
  std::sort(violations.begin(), violations.end());
  if (!violations.empty()) {
    state.counters["viol_p50"] = violations[violations.size() / 2];
    state.counters["viol_max"] = violations.back();
  }
  state.counters["qp_iters_max"] = static_cast<double>(qp_iterations_max);
  state.counters["qp_iters_gt2_frac"] = static_cast<double>(qp_over2) / std::max(cycles, 1L);
  state.counters["cost_mean"] = cycles >= kCostCycles ? cost_sum / kCostCycles : -1.0;
}

BENCHMARK(BM_RtiIteration)
    ->ArgNames({"N", "tol_exp"})
    ->Args({10, 6})
    ->Args({20, 6})
    ->Args({50, 6})
    ->Args({20, 4})
    ->Args({20, 8})
    ->UseManualTime()
    ->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
