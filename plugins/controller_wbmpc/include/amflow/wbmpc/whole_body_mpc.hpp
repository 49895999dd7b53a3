#pragma once
/// @file
/// Whole-body MPC of the paper solved by SQP real-time iteration
/// (acados-style): prepare() linearises the nonlinear least-squares OCP
/// around the current (shifted) iterate with a Gauss-Newton Hessian;
/// feedback(x0) solves the QP with the measured state and takes the full
/// step; advance() records the applied control and shifts the iterate by one
/// interval (the warm start of the next cycle).
///
/// Typical loop:  prepare();  u = feedback(x_meas);  apply(u);  advance();
///                set_reference(k, ...) for the new horizon;  repeat.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "amflow/arm/arm_description.hpp"
#include "amflow/arm/arm_jacobian.hpp"
#include "amflow/wbmpc/model.hpp"
#include "amflow/wbmpc/ocp_qp.hpp"
#include "amflow/wbmpc/options.hpp"

namespace amflow::wbmpc {

enum class MpcStatus {
  kOk,                ///< QP solved (or stopped at max iterations within accept_tolerance)
  kFallbackShifted,   ///< QP failed: output from the shifted previous solution
  kFallbackHover,     ///< QP failed and no usable previous solution: hover
};

const char* to_string(MpcStatus s);

struct Summary {
  MpcStatus status = MpcStatus::kOk;
  QpSummary qp;               ///< the last QP solve
  double cost = 0.0;          ///< paper cost sum l_k + l_N at the last linearisation point
  int fallback_count = 0;     ///< total feedback() calls that fell back
  int consecutive_failures = 0;
  /// One line for logs (allocates: not for the real-time path).
  std::string brief_report() const;
};

/// EE reference of one stage (paper p_E^d, eta_E^d) and the base attitude
/// reference eta_B^d = (0, 0, yaw of the EE reference) derived from it.
struct StageReference {
  Eigen::Vector3d ee_position = Eigen::Vector3d::Zero();      ///< world, m
  Eigen::Matrix3d ee_rotation = Eigen::Matrix3d::Identity();  ///< world_R_ee
  Eigen::Vector3d base_attitude = Eigen::Vector3d::Zero();    ///< eta_B^d, rad
};

class WholeBodyMpc {
 public:
  /// @throws std::invalid_argument if !options.is_valid() (message names the
  /// field) or the arm does not have kNq joints.
  explicit WholeBodyMpc(const Options& options,
                        const arm::ArmDescription& arm = arm::default_arm());

  const Options& options() const { return opt_; }
  const DiscreteModel& model() const { return model_; }
  int horizon() const { return n_; }

  /// u0 = hover: f = 0 (gravity is excluded from f), tau = 0, q_ref = q0.
  const ControlVector& hover_control() const { return u_hover_; }

  /// Sets the iterate to hover at x0 (x_k = rollout of hover from x0) and
  /// u_{-1} = hover. Call once before the first cycle.
  void initialize(const StateVector& x0);

  /// EE reference of stage k = 0..N: position (world, m) and ZYX Euler
  /// angles eta_E^d (rad). @note real-time safe.
  void set_reference_euler(int k, const Eigen::Vector3d& ee_position,
                           const Eigen::Vector3d& ee_euler);
  /// Same with a rotation matrix world_R_ee.
  void set_reference(int k, const Eigen::Vector3d& ee_position, const Eigen::Matrix3d& ee_rotation);
  const StageReference& reference(int k) const { return ref_[static_cast<std::size_t>(k)]; }

  /// u_{-1} of the rate penalty: the control applied before this horizon.
  void set_previous_control(const ControlVector& u) { u_prev_ = u; }

  /// Preparation phase: builds the QP around the current iterate.
  /// @note real-time safe (no allocation).
  void prepare();
  /// Feedback phase: solves the QP with x_0 = x_meas, updates the iterate and
  /// returns the control to apply (finite, within the bounds; never NaN).
  /// @note real-time safe (no allocation).
  const ControlVector& feedback(const StateVector& x_meas);
  /// Declares feedback()'s control applied (it becomes u_{-1}) and shifts the
  /// iterate one interval (the last interval repeats the last control).
  /// @note real-time safe.
  void advance();

  /// Pins the arm's joint references over the whole horizon at q (the
  /// controller holds the arm while its encoders are silent): the MPC then
  /// plans base-only tracking with the arm it will actually have. Until
  /// release_arm(). @note real-time safe.
  void set_arm_hold(const Eigen::Matrix<double, kNq, 1>& q) {
    arm_hold_ = q;
    arm_held_ = true;
    prepared_ = false;
  }
  void release_arm() {
    if (arm_held_) prepared_ = false;
    arm_held_ = false;
  }
  bool arm_held() const { return arm_held_; }

  /// Fault injection (tests, fault campaigns): while set, feedback() solves
  /// nothing and takes its QP-failure path (counted as a fallback).
  void set_forced_failure(bool on) { forced_failure_ = on; }

  const Summary& summary() const { return summary_; }
  const StateVector& x(int k) const { return xbar_[static_cast<std::size_t>(k)]; }
  const ControlVector& u(int k) const { return ubar_[static_cast<std::size_t>(k)]; }
  /// Overwrites the iterate's controls (and rolls the states out from x(0)).
  void set_controls(const std::vector<ControlVector>& u);

  /// The paper's cost sum_k l_k(x_k, u_k) + l_N(x_N) of the current iterate
  /// (evaluates the FK; for tests and logs).
  double current_cost() const;
  /// The same cost for an arbitrary trajectory (x: N+1 states, u: N controls).
  double cost(const std::vector<StateVector>& x, const std::vector<ControlVector>& u) const;

 private:
  double stage_state_cost(int k, const StateVector& x) const;
  double stage_control_cost(int k, const ControlVector& u, const ControlVector& u_before) const;
  void rollout_from(const StateVector& x0);

  Options opt_;
  int n_;
  DiscreteModel model_;
  arm::WholeBodyKinematics kin_;
  RiccatiIpm qp_;
  ControlVector u_hover_;
  ControlVector u_prev_;
  ControlVector u_out_;
  std::vector<StateVector> xbar_;
  std::vector<ControlVector> ubar_;
  std::vector<StageReference> ref_;
  arm::WholeBodyFkDerivatives fk_;
  Summary summary_;
  bool prepared_ = false;
  bool forced_failure_ = false;
  bool arm_held_ = false;
  Eigen::Matrix<double, kNq, 1> arm_hold_ = Eigen::Matrix<double, kNq, 1>::Zero();
};

}  // namespace amflow::wbmpc
