#include "amflow/control/safe_reaction.hpp"

#include <algorithm>
#include <cmath>

namespace amflow::control {

const char* to_string(StateUse u) {
  switch (u) {
    case StateUse::kFull:
      return "full";
    case StateUse::kAttitudeOnly:
      return "attitude_only";
    case StateUse::kNone:
      return "none";
  }
  return "unknown";
}

StateUse state_use(const Watchdog& state, const msgs::BaseState* s) {
  if (!s) return StateUse::kNone;
  if (state.armed() && !state.active() && s->p.allFinite() && s->v.allFinite() &&
      s->eta.allFinite() && s->omega.allFinite() && !(s->flags & msgs::BaseState::kUnreliable))
    return StateUse::kFull;
  if (state.receiving() && s->eta.allFinite() && s->omega.allFinite())
    return StateUse::kAttitudeOnly;
  return StateUse::kNone;
}

HoldTarget hold_target(const Eigen::Vector3d& anchor, SafetyPhase phase, double descent_time,
                       const SafetyOptions& o, double z) {
  HoldTarget t;
  t.position = anchor;
  if (phase != SafetyPhase::kDescend) return t;
  t.position.z() -= o.descent_speed * std::max(descent_time, 0.0);
  t.velocity.z() = -o.descent_speed;
  if (std::isfinite(z)) t.position.z() = std::max(t.position.z(), z - o.max_descent_lead);
  return t;
}

BaseWrench safe_wrench(const BasePd& pd, StateUse use, const msgs::BaseState& s,
                       const HoldAnchor& anchor, SafetyPhase phase, double descent_time,
                       const SafetyOptions& o) {
  BaseWrench w;
  switch (use) {
    case StateUse::kFull: {
      const HoldTarget t = hold_target(anchor.position, phase, descent_time, o, s.p.z());
      w = pd.compute(s, t.position, t.velocity, anchor.yaw);
      break;
    }
    case StateUse::kAttitudeOnly: {
      const HoldTarget t = hold_target(anchor.position, phase, descent_time, o, NAN);
      // The position is what is not trusted: no position error, so pd's
      // force is m kd (v_des - v) alone.
      msgs::BaseState u = s;
      u.p = t.position;
      if (!u.v.allFinite()) u.v = t.velocity;
      w = pd.compute(u, t.position, t.velocity, anchor.yaw);
      break;
    }
    case StateUse::kNone: {
      w.tau = anchor.trim_torque;
      if (w.tau.allFinite() && w.tau.norm() > pd.params().max_torque)
        w.tau *= pd.params().max_torque / w.tau.norm();
      if (phase == SafetyPhase::kDescend) {
        const double a = kOpenLoopThrustDeficit * kGravity;
        const double v0 = std::isfinite(anchor.velocity.z()) ? anchor.velocity.z() : 0.0;
        const double t_accel = std::max(0.0, (o.descent_speed + v0) / a);
        if (descent_time < t_accel) w.f.z() = -kOpenLoopThrustDeficit * pd.params().mass * kGravity;
      }
      break;
    }
  }
  if (!w.f.allFinite()) w.f.setZero();
  if (!w.tau.allFinite()) w.tau.setZero();
  return w;
}

}  // namespace amflow::control
