#pragma once
/// @file
/// The reaction of both controllers to a guard: hold the latched pose, then
/// descend, with as much feedback as the state estimate still allows.

#include <Eigen/Core>
#include <cmath>

#include "amflow/control/base_pd.hpp"
#include "amflow/control/safety_supervisor.hpp"
#include "amflow/msgs/base_state.hpp"

namespace amflow::control {

/// How much of the latest BaseState the reaction may use.
enum class StateUse {
  kFull,          ///< good: position, velocity, attitude, rates
  kAttitudeOnly,  ///< still arriving but unreliable (or p non-finite): attitude, rates, velocity
  kNone,          ///< nothing arrives (or no finite attitude): open loop
};
const char* to_string(StateUse u);

/// kFull when the state watchdog is inactive; kAttitudeOnly when samples
/// still arrive and the latest has a finite attitude and rate; else kNone.
StateUse state_use(const Watchdog& state, const msgs::BaseState* latest);

/// Where the reaction holds: the last good pose when the guard began.
struct HoldAnchor {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< world, m
  double yaw = 0.0;                                    ///< rad
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  ///< last good velocity, world, m/s
  /// The trim torque: a low-pass (kTrimTimeConstant) of the torque commanded
  /// while the state was good, body, N m. What kept the vehicle level
  /// against its centre-of-mass offset; the open-loop reaction holds it.
  Eigen::Vector3d trim_torque = Eigen::Vector3d::Zero();
};

/// Time constant of the trim-torque low-pass, s.
inline constexpr double kTrimTimeConstant = 2.0;
/// One step of that low-pass over dt seconds (a non-finite sample is skipped).
inline void update_trim(Eigen::Vector3d& trim, const Eigen::Vector3d& tau, double dt) {
  if (!tau.allFinite() || !(dt > 0.0)) return;
  trim += (1.0 - std::exp(-dt / kTrimTimeConstant)) * (tau - trim);
}

/// Target of the held point: the anchor, and after the hold the anchor
/// lowered at descent_speed (v_des = -descent_speed z). With a measured
/// height `z` (finite) the target never leads it by more than
/// max_descent_lead, so on the ground the downward push stays bounded.
struct HoldTarget {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
};
HoldTarget hold_target(const Eigen::Vector3d& anchor, SafetyPhase phase, double descent_time,
                       const SafetyOptions& o, double z);

/// Fraction of the weight by which the open-loop descent (no state at all)
/// thrusts below hover, until dead reckoning from the last good velocity
/// says it descends at descent_speed; then hover thrust (f = 0).
inline constexpr double kOpenLoopThrustDeficit = 0.05;
inline constexpr double kGravity = 9.81;  ///< m/s^2

/// The reaction's base wrench (f world, gravity excluded; tau body):
/// - kFull: pd to hold_target() on the state s;
/// - kAttitudeOnly: pd's attitude law to the level anchor yaw, and velocity
///   damping toward the target velocity (no position term: the position is
///   what is not trusted); a non-finite v gives no force term;
/// - kNone: tau = the anchor's trim torque (no attitude feedback is
///   possible: hold what kept the vehicle level; f is world-frame, so the
///   thrust direction stays vertical as long as the allocation can hold it),
///   f = 0 (hover thrust) in the hold, and in the descent
///   f_z = -kOpenLoopThrustDeficit m g until the dead-reckoned vertical
///   speed reaches descent_speed, then 0.
/// Finite and within pd's limits for any input.
/// @note real-time safe.
BaseWrench safe_wrench(const BasePd& pd, StateUse use, const msgs::BaseState& s,
                       const HoldAnchor& anchor, SafetyPhase phase, double descent_time,
                       const SafetyOptions& o);

}  // namespace amflow::control
