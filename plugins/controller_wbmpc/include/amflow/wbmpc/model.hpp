#pragma once
/// @file
/// Dimensions, index layout and the discretised whole-body model of the paper
/// (eq. mpc_state_control, mpc_dynamics).
///
/// x = [p (world, m), v (world, m/s), eta (ZYX roll/pitch/yaw, rad),
///      omega (rad/s), q (arm joints, rad)]            (16)
/// u = [f (world, N, gravity excluded), tau (body, N m), q_ref (rad)]   (10)
///
/// Continuous model: p' = v, v' = f/m, eta' = omega, omega' = I^-1 tau,
/// q' = k_q (q_ref - q). It is linear and time invariant, so it is discretised
/// *exactly* under a zero-order hold on u: x+ = A x + B u with
/// A = expm(Ac dt), B = int_0^dt expm(Ac s) ds Bc, written in closed form
/// (double integrators and first-order lags). This is exact, cheaper than
/// RK4 and gives constant Jacobians that prepare() never has to recompute.

#include <Eigen/Core>

namespace amflow::wbmpc {

inline constexpr int kNx = 16;  ///< state dimension
inline constexpr int kNu = 10;  ///< control dimension
inline constexpr int kNq = 4;   ///< arm joints

/// Offsets of the blocks of x.
inline constexpr int kIdxP = 0, kIdxV = 3, kIdxEta = 6, kIdxOmega = 9, kIdxQ = 12;
/// Offsets of the blocks of u.
inline constexpr int kIdxF = 0, kIdxTau = 3, kIdxQref = 6;

using StateVector = Eigen::Matrix<double, kNx, 1>;
using ControlVector = Eigen::Matrix<double, kNu, 1>;
using StateMatrix = Eigen::Matrix<double, kNx, kNx>;
using InputMatrix = Eigen::Matrix<double, kNx, kNu>;

/// Physical parameters of the lightweight whole-body model.
struct ModelParameters {
  double mass = 5.0;                                          ///< total mass m, kg
  Eigen::Vector3d inertia = Eigen::Vector3d(0.09, 0.09, 0.16);  ///< diag(Ix, Iy, Iz), kg m^2
  double k_q = 12.5;  ///< joint servo bandwidth k_q, 1/s (1 / servo_time_constant)
};

/// x+ = A x + B u over one step dt (s), exact zero-order-hold discretisation.
struct DiscreteModel {
  StateMatrix A = StateMatrix::Identity();
  InputMatrix B = InputMatrix::Zero();

  /// Builds A, B. Requires dt > 0, mass > 0, inertia > 0, k_q >= 0.
  static DiscreteModel exact(const ModelParameters& params, double dt);

  /// One step of the discrete dynamics.
  StateVector step(const StateVector& x, const ControlVector& u) const { return A * x + B * u; }
};

/// Continuous-time right-hand side x' = fc(x, u) (for tests and simulators).
StateVector continuous_dynamics(const ModelParameters& params, const StateVector& x,
                                const ControlVector& u);

}  // namespace amflow::wbmpc
