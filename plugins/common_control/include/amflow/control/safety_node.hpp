#pragma once
/// @file
/// The guards' node parameters, log lines and metrics, declared once for
/// both controllers (wbmpc and ik_controller) so that they stay the same.

#include <cmath>
#include <memory>
#include <string>

#include "amflow/control/safety_supervisor.hpp"
#include "amflow/math/plan_sampling.hpp"
#include "amflow/msgs/base_state.hpp"
#include "amflow/msgs/ee_plan.hpp"
#include "amflow/msgs/joint_state.hpp"
#include "amflow/node.hpp"

namespace amflow::control {

/// A BaseState the controllers may fly on: finite and not flagged kUnreliable.
inline bool good_state(const msgs::BaseState& s) {
  return s.p.allFinite() && s.v.allFinite() && s.eta.allFinite() && s.omega.allFinite() &&
         !(s.flags & msgs::BaseState::kUnreliable);
}
/// A plan with waypoints, every one finite (a non-finite value is a stale plan).
inline bool good_plan(const msgs::EePlan& p) {
  if (p.waypoints.empty()) return false;
  for (const auto& w : p.waypoints)
    if (!w.position.allFinite() || !w.orientation.coeffs().allFinite() ||
        !std::isfinite(w.gripper_width))
      return false;
  return true;
}
/// Joint states with `dof` finite positions.
inline bool good_joints(const msgs::JointState& j, std::size_t dof) {
  if (j.position.size() != dof) return false;
  for (double q : j.position)
    if (!std::isfinite(q)) return false;
  return true;
}

/// Declares guards, state_timeout, plan_timeout, joints_timeout, hold_time,
/// descent_speed (defaults: SafetyOptions).
inline void describe_safety_params(NodeSpec& s) {
  const SafetyOptions d;
  s.param("guards", d.enabled,
          "react to stale or unreliable inputs (hold, then descend; docs/controllers.md, "
          "\"Guards\"); false: count them only");
  s.param("state_timeout", d.state_timeout,
          "no good BaseState (finite, not flagged kUnreliable) for this long, by its stamp: hold, "
          "then descend")
      .unit("s")
      .range(1e-3, 60.0);
  s.param("plan_timeout", d.plan_timeout,
          "no EE plan for this long (by its stamp), or its samples exhausted: hold the pose "
          "reached, then descend")
      .unit("s")
      .range(1e-3, 60.0);
  s.param("joints_timeout", d.joints_timeout,
          "no finite joint states for this long: the arm is held at its last reference")
      .unit("s")
      .range(1e-3, 60.0);
  s.param("hold_time", d.hold_time, "how long a guard holds before it descends")
      .unit("s")
      .range(0.0, 600.0);
  s.param("descent_speed", d.descent_speed, "speed of the guards' descent")
      .unit("m/s")
      .range(0.0, 2.0);
}

/// Reads what describe_safety_params() declared; `get(key)` returns the
/// parameter as double (bool through `enabled`).
template <class Get>
SafetyOptions read_safety_params(bool enabled, Get&& get) {
  SafetyOptions o;
  o.enabled = enabled;
  o.state_timeout = get("state_timeout");
  o.plan_timeout = get("plan_timeout");
  o.joints_timeout = get("joints_timeout");
  o.hold_time = get("hold_time");
  o.descent_speed = get("descent_speed");
  return o;
}

/// One log line per guard entry and exit, and per phase change (allocates:
/// only on transitions, which are rare).
inline void log_guard_transitions(Logger& log, const SafetySupervisor& s, Time now) {
  auto one = [&](const char* name, const Watchdog& w, const char* reaction) {
    if (w.entered())
      log.warn("guard ", name, ": entered at t = ", now.seconds(), " s (newest good sample ",
               w.age(), " s old, timeout ", w.timeout(), " s): ", reaction);
    if (w.exited()) log.info("guard ", name, ": exited at t = ", now.seconds(), " s");
  };
  one("state", s.state(), "hold, then descend");
  one("plan", s.plan(), "hold the pose reached, then descend");
  one("joints", s.joints(), "arm held at its last reference");
  if (s.phase_changed())
    log.warn("guard reaction: ", to_string(s.phase()), " at t = ", now.seconds(), " s");
}

/// What the guards decided in one controller step (step_guards()).
struct GuardStep {
  bool was_guard = false;  ///< a guard reaction was active before this step
  bool guard = false;      ///< one is active now
  SafetyPhase phase = SafetyPhase::kNormal;  ///< the reaction now
};

/// The guards' part of a controller's step, the same in every controller:
/// the inputs' stamps go to their watchdogs (a non-finite or unreliable
/// sample is no fresher than a missing one), `last_plan` keeps the last
/// finite plan (a non-finite one is never sampled), the supervisor updates
/// (an exhausted plan counts as stalled) and its transitions are logged.
inline GuardStep step_guards(SafetySupervisor& s, Logger& log, Time now,
                             const msgs::BaseState* state, bool state_ok,
                             const msgs::JointState* joints, bool joints_ok,
                             const std::shared_ptr<const msgs::EePlan>& plan,
                             std::shared_ptr<const msgs::EePlan>& last_plan) {
  if (state) s.state().observe(state->stamp, state_ok);
  if (joints) s.joints().observe(joints->stamp, joints_ok);
  if (plan) {
    const bool ok = good_plan(*plan);
    s.plan().observe(plan->stamp, ok);
    if (ok) last_plan = plan;
  }
  const bool exhausted = last_plan && math::sample_plan(*last_plan, now).held;
  GuardStep g;
  g.was_guard = s.phase() != SafetyPhase::kNormal;
  g.phase = s.update(now, exhausted);
  g.guard = g.phase != SafetyPhase::kNormal;
  log_guard_transitions(log, s, now);
  return g;
}

/// <prefix>guard.<state|plan|joints>.events / .seconds,
/// <prefix>guard.hold_seconds, <prefix>guard.descend_seconds.
inline void write_guard_metrics(Context& ctx, const std::string& prefix, const SafetySupervisor& s,
                                double hold_seconds, double descend_seconds) {
  auto one = [&](const char* name, const Watchdog& w) {
    ctx.set_metric(prefix + "guard." + name + ".events", static_cast<double>(w.events()));
    ctx.set_metric(prefix + "guard." + name + ".seconds", w.seconds());
  };
  one("state", s.state());
  one("plan", s.plan());
  one("joints", s.joints());
  ctx.set_metric(prefix + "guard.hold_seconds", hold_seconds);
  ctx.set_metric(prefix + "guard.descend_seconds", descend_seconds);
}

}  // namespace amflow::control
