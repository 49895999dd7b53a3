#pragma once
/// @file
/// A structure-exploiting primal-dual interior-point solver for the
/// box-constrained optimal-control QP that one SQP-RTI iteration produces
/// (HPIPM-like: Mehrotra predictor-corrector, each Newton system solved by a
/// Riccati recursion in O(N (nx + nu)^3)).
///
/// The QP, for stages k = 0..N (u_k only for k < N):
///
///   min  sum_k  1/2 x_k^T Q_k x_k + u_k^T S_k x_k + 1/2 u_k^T R_k u_k + q_k^T x_k + r_k^T u_k
///      + sum_{k=1}^{N-1} u_k^T C_k u_{k-1}                 (input-rate coupling)
///   s.t. x_0 = x_init,
///        x_{k+1} = A_k x_k + B_k u_k + b_k,               k = 0..N-1
///        x_lower_k <= x_k <= x_upper_k,                   k = 1..N
///        u_lower_k <= u_k <= u_upper_k,                   k = 0..N-1
///
/// The coupling term C_k (the paper's ||u_k - u_{k-1}||_{R_Delta}) is handled
/// inside the recursion by carrying u_{k-1} in the value function
/// V_k(x_k, u_{k-1}), which is exact and avoids augmenting the 16-state.
/// Infinite bounds (+-inf) are ignored. Everything is allocated in the
/// constructor; solve() does not allocate.

#include <Eigen/Core>
#include <vector>

#include "amflow/wbmpc/internal/small_kernels.hpp"
#include "amflow/wbmpc/model.hpp"

namespace amflow::wbmpc {

/// Number of boxed variables per stage, z = [x; u].
inline constexpr int kNz = kNx + kNu;
using StageVector = Eigen::Matrix<double, kNz, 1>;

/// Data of one QP stage. For k == N only Q, q and the state bounds are read;
/// for k == 0 the state bounds and C are ignored.
struct QpStage {
  StateMatrix Q = StateMatrix::Zero();
  Eigen::Matrix<double, kNu, kNx> S = Eigen::Matrix<double, kNu, kNx>::Zero();
  Eigen::Matrix<double, kNu, kNu> R = Eigen::Matrix<double, kNu, kNu>::Identity();
  Eigen::Matrix<double, kNu, kNu> C = Eigen::Matrix<double, kNu, kNu>::Zero();  ///< u_k^T C u_{k-1}
  StateVector q = StateVector::Zero();
  ControlVector r = ControlVector::Zero();
  StateMatrix A = StateMatrix::Identity();
  InputMatrix B = InputMatrix::Zero();
  StateVector b = StateVector::Zero();
  StateVector x_lower = StateVector::Constant(-kInf);
  StateVector x_upper = StateVector::Constant(kInf);
  ControlVector u_lower = ControlVector::Constant(-kInf);
  ControlVector u_upper = ControlVector::Constant(kInf);
  static constexpr double kInf = 1e300;  // anything >= 1e20 in magnitude counts as no bound
};

struct IpmOptions {
  int max_iterations = 30;
  double tol_stationarity = 1e-8;    ///< inf-norm of the Lagrangian gradient
  double tol_feasibility = 1e-8;     ///< inf-norm of bound/slack and dynamics residuals
  double tol_complementarity = 1e-8; ///< mean s*lambda
  double fraction_to_boundary = 0.995;
  double initial_slack = 1.0;        ///< lower limit of the initial slacks and multipliers
  double regularization = 1e-10;     ///< added to the reduced control Hessian
  /// Warm start (for SQP-RTI): if true and the previous solve() ended with
  /// finite multipliers, the bound multipliers start from that solution (as
  /// moved by shift_warm_start()) and the slacks from the bound distances of
  /// the primal start z = 0, both floored at warm_start_floor, instead of
  /// initial_slack. The primal start is z = 0 in both cases.
  bool warm_start = false;
  double warm_start_floor = 1e-3;
  /// Early stop (for SQP-RTI; 0 = off): after this many iterations, stop
  /// (status kMaxIterations) as soon as the iterate z violates no bound by
  /// more than early_stop_violation; max_iterations stays the hard limit.
  /// The summary's stationarity/feasibility residuals are then the
  /// propagated ones ((1 - alpha) per step), not recomputed from the data.
  int early_stop_iterations = 0;
  double early_stop_violation = 1e-5;
};

enum class QpStatus { kSolved, kMaxIterations, kNumericalFailure };

/// Name of a status for reports.
const char* to_string(QpStatus s);

struct QpSummary {
  QpStatus status = QpStatus::kNumericalFailure;
  int iterations = 0;
  double res_stationarity = 0.0;
  double res_feasibility = 0.0;
  double res_complementarity = 0.0;
  /// max over bounded entries of the bound violation of the returned z
  /// (max(lb - z, z - ub, 0)); the slacks do not enter.
  double bound_violation = 0.0;
};

class RiccatiIpm {
 public:
  /// Allocates everything for horizon N >= 1.
  explicit RiccatiIpm(int horizon, const IpmOptions& options = {});

  int horizon() const { return n_; }
  IpmOptions& options() { return opt_; }

  /// Stage data, k = 0..N. Edit in place before solve().
  QpStage& stage(int k) { return data_[static_cast<std::size_t>(k)]; }
  const QpStage& stage(int k) const { return data_[static_cast<std::size_t>(k)]; }
  void set_initial_state(const StateVector& x0) { x_init_ = x0; }

  /// Solves the QP. @note real-time safe: no allocation, no exceptions.
  QpStatus solve();

  const QpSummary& summary() const { return summary_; }
  /// Moves the stored bound multipliers one stage forward (stage k takes
  /// stage k+1's; the last control's are kept), for the next warm start
  /// after an MPC shift.
  void shift_warm_start();
  /// Forgets the stored multipliers: the next solve() starts cold.
  void reset_warm_start() { warm_valid_ = false; }
  /// Primal solution x_k (k = 0..N), u_k (k = 0..N-1).
  const StateVector& x(int k) const { return w(k).x; }
  const ControlVector& u(int k) const { return w(k).u; }
  /// Multiplier of x_k = A x_{k-1} + B u_{k-1} + b (Lagrangian term
  /// pi_k^T (A x_{k-1} + B u_{k-1} + b - x_k)), k = 1..N.
  const StateVector& pi(int k) const { return w(k).pi; }
  /// Bound multipliers (>= 0) of z_k = [x_k; u_k]: lower and upper.
  const StageVector& lambda_lower(int k) const { return w(k).ll; }
  const StageVector& lambda_upper(int k) const { return w(k).lu; }

 private:
  struct Work {
    StateVector x, x_new, pi, pi_new;  // *_new: the Newton step of the last solve
    ControlVector u, u_new;
    StageVector lb, ub, has_lb, has_ub;
    StageVector sl, su, ll, lu;                   // slacks and multipliers
    StageVector dsl_aff, dsu_aff, dll_aff, dlu_aff;  // steps (affine, then the applied ones)
    StageVector rcl, rcu;                         // complementarity residuals of the current rhs
    StageVector sigma, g_mod;                     // barrier Hessian diagonal, Newton rhs
    StageVector rz;                               // Lagrangian gradient (stationarity residual)
    StateMatrix Pxx;                      // value function V_k(x_k, u_{k-1}): Hessian blocks
    Eigen::Matrix<double, kNx, kNu> Pxw;
    Eigen::Matrix<double, kNu, kNu> Pww;
    StateVector px;                       // ... and gradient
    ControlVector pw;
    Eigen::Matrix<double, kNu, kNu> L;    // Cholesky factor of the reduced control Hessian
    ControlVector L_inv_diag;
    Eigen::Matrix<double, kNu, kNx, Eigen::RowMajor> M;             // L^{-1} H_ux
    Eigen::Matrix<double, kNu, kNu, Eigen::RowMajor> Nw;             // L^{-1} C
    ControlVector m;                      // L^{-1} h_u
    detail::SparseColumns<kNx, kNx> A;    // structural non-zeros of the stage's A, B
    detail::SparseColumns<kNx, kNu> B;
    bool S_zero = false;
    bool C_lower = false;                 // C lower triangular (diagonal in the MPC): so is Nw
    bool analyzed = false;                // A, B below hold the data A_seen, B_seen
    StateMatrix A_seen;
    InputMatrix B_seen;
  };
  Work& w(int k) { return work_[static_cast<std::size_t>(k)]; }
  const Work& w(int k) const { return work_[static_cast<std::size_t>(k)]; }

  void analyze();  // sparsity of A, B and whether S = 0, per stage
  void initialize();
  bool factorize();
  void solve_vectors(bool with_multipliers);  // backward vector pass + forward pass: the step into *_new
  void build_gradient(double sigma_mu, bool corrector);
  double step_length(double* mu_aff, bool affine);
  void compute_residuals();

  int n_;
  IpmOptions opt_;
  std::vector<QpStage> data_;
  std::vector<Work> work_;
  StateVector x_init_ = StateVector::Zero();
  int n_bounds_ = 0;
  bool warm_valid_ = false;
  QpSummary summary_;
  QpStatus finish(QpStatus s);
  double bound_violation() const;
};

}  // namespace amflow::wbmpc
