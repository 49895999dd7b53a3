#pragma once
/// @file
/// The guards both controllers share (state estimate, EE plan, joint states)
/// and the "hold, then descend" sequencing of their reaction.

#include <string>

#include "amflow/control/watchdog.hpp"

namespace amflow::control {

/// Parameters of the guards (the same node parameters in wbmpc and
/// ik_controller; docs/controllers.md, "Guards").
struct SafetyOptions {
  bool enabled = true;          ///< false: no guard reacts (they still count)
  double state_timeout = 0.1;   ///< s without a good (finite, reliable) BaseState
  double plan_timeout = 1.0;    ///< s without an EE plan (by its stamp), or its samples exhausted
  double joints_timeout = 0.1;  ///< s without finite joint states
  double hold_time = 2.0;       ///< s of hold before the descent
  double descent_speed = 0.3;   ///< m/s
  /// The descending target leads the measured height by at most this: on the
  /// ground the push stays m (kp lead + kd descent_speed), below the weight.
  double max_descent_lead = 0.2;  ///< m
  /// Checks every field; `why` names the first bad one.
  bool is_valid(std::string* why) const;
};

/// kNormal: the controller's own law. kHold: hold the latched pose. kDescend:
/// descend from it at descent_speed (latched: a vehicle that has begun to
/// land goes on landing even if the inputs come back).
enum class SafetyPhase { kNormal, kHold, kDescend };
const char* to_string(SafetyPhase p);

/// Three watchdogs and the phase. Per step: observe the inputs on the
/// watchdogs, then update(). The base reaction (hold, descend) follows the
/// state and plan guards; the joints guard only freezes the arm reference.
/// @note real-time safe (no allocation).
class SafetySupervisor {
 public:
  explicit SafetySupervisor(const SafetyOptions& o = {});
  const SafetyOptions& options() const { return o_; }

  Watchdog& state() { return state_; }
  Watchdog& plan() { return plan_; }
  Watchdog& joints() { return joints_; }
  const Watchdog& state() const { return state_; }
  const Watchdog& plan() const { return plan_; }
  const Watchdog& joints() const { return joints_; }

  /// Updates the watchdogs (plan_exhausted forces the plan guard) and the
  /// phase. Returns the phase.
  SafetyPhase update(Time now, bool plan_exhausted = false);
  SafetyPhase phase() const { return phase_; }
  /// The phase changed at the last update().
  bool phase_changed() const { return changed_; }
  /// s since the descent began (0 before it).
  double descent_time(Time now) const;
  /// Time the hold began (valid while phase() != kNormal).
  Time hold_since() const { return hold_since_; }
  /// The arm reference must be frozen (joints guard active and enabled).
  bool hold_arm() const { return o_.enabled && joints_.active(); }

 private:
  SafetyOptions o_;
  Watchdog state_, plan_, joints_;
  SafetyPhase phase_ = SafetyPhase::kNormal;
  Time hold_since_, descend_since_;
  bool changed_ = false;
};

}  // namespace amflow::control
