#pragma once
/// @file
/// Options of the whole-body MPC (paper eq. mpc_ocp, mpc_stage_cost).
/// All weights are the diagonals of the paper's weight matrices; the cost is
/// exactly sum_k l_k + l_N with ||r||_W^2 = r^T diag(W) r.

#include <Eigen/Core>
#include <string>

#include "amflow/wbmpc/model.hpp"
#include "amflow/wbmpc/ocp_qp.hpp"

namespace amflow::wbmpc {

/// Weights of the state-dependent terms (stage and terminal cost).
struct StateWeights {
  Eigen::Vector3d ee_position = Eigen::Vector3d::Constant(200.0);   ///< Q_p, 1/m^2
  Eigen::Vector3d ee_orientation = Eigen::Vector3d::Constant(10.0); ///< Q_eta, 1/rad^2
  Eigen::Vector3d velocity = Eigen::Vector3d::Constant(1.0);        ///< Q_v, s^2/m^2
  Eigen::Vector3d attitude = Eigen::Vector3d(20.0, 20.0, 2.0);      ///< Q_B, 1/rad^2
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Constant(0.5);  ///< Q_omega
  Eigen::Vector4d joints = Eigen::Vector4d::Constant(1.0);          ///< Q_q, 1/rad^2
};

struct Options {
  int horizon = 20;   ///< N, shooting intervals
  double dt = 0.05;   ///< s, interval length
  ModelParameters model;
  StateWeights stage;     ///< state terms of l_k
  StateWeights terminal;  ///< l_N (tracking + state regularisation, no control terms)
  /// R (on u - u0) and R_Delta (on u_k - u_{k-1}); u = [f (N), tau (N m), q_ref (rad)].
  ControlVector control_weight =
      (ControlVector() << 1e-2, 1e-2, 1e-2, 1.0, 1.0, 1.0, 0.5, 0.5, 0.5, 0.5).finished();
  ControlVector control_rate_weight = ControlVector::Constant(1e-2);
  /// Nominal arm posture q0 (rad), also the hover control's q_ref.
  Eigen::Vector4d q_nominal = Eigen::Vector4d(0.0, 0.3, -0.6, 0.3);
  /// Box bounds on x_k (k = 1..N) and u_k; +-1e20 or beyond means unbounded.
  StateVector x_lower = StateVector::Constant(-1e30);
  StateVector x_upper = StateVector::Constant(1e30);
  ControlVector u_lower = ControlVector::Constant(-1e30);
  ControlVector u_upper = ControlVector::Constant(1e30);
  /// The QP solver's options (tolerances, iteration limit, warm start).
  IpmOptions qp = rti_qp_options();
  /// A QP that stops at max_iterations is still used if its returned step
  /// violates no bound by more than this and (unless accept_inexact_qp) all
  /// its residuals are below this.
  double accept_tolerance = 1e-4;
  /// SQP-RTI only needs an approximate QP solution: with this set, a QP
  /// stopped at qp.max_iterations is used if it is finite and within the
  /// bounds (its stationarity and complementarity are not checked).
  bool accept_inexact_qp = true;

  /// The production QP settings of the RTI loop (see the README):
  /// warm-started multipliers, stop after 2 IPM iterations once the step is
  /// within the bounds, at most 8. Set early_stop_iterations = 0 and
  /// max_iterations = 30 for a converged QP.
  static IpmOptions rti_qp_options() {
    IpmOptions o;
    o.max_iterations = 8;
    o.warm_start = true;
    o.early_stop_iterations = 2;
    return o;
  }

  /// Options with the arm's joint limits, the paper-like tilt limits and
  /// actuator limits filled in (see the README for the numbers).
  static Options with_default_bounds();

  /// False (and, if `why` is not null, a message naming the offending field)
  /// for non-positive dt/horizon/mass/inertia, negative k_q or weights,
  /// lower > upper bounds or non-finite values.
  bool is_valid(std::string* why) const;
};

}  // namespace amflow::wbmpc
