#include "amflow/control/safety_supervisor.hpp"

#include <cmath>

namespace amflow::control {

namespace {
bool positive(double v) { return std::isfinite(v) && v > 0.0; }
}  // namespace

bool SafetyOptions::is_valid(std::string* why) const {
  auto fail = [&](const char* s) {
    if (why) *why = s;
    return false;
  };
  if (!positive(state_timeout)) return fail("state_timeout must be > 0 s");
  if (!positive(plan_timeout)) return fail("plan_timeout must be > 0 s");
  if (!positive(joints_timeout)) return fail("joints_timeout must be > 0 s");
  if (!(std::isfinite(hold_time) && hold_time >= 0.0)) return fail("hold_time must be >= 0 s");
  if (!(std::isfinite(descent_speed) && descent_speed >= 0.0))
    return fail("descent_speed must be >= 0 m/s");
  if (!positive(max_descent_lead)) return fail("max_descent_lead must be > 0 m");
  return true;
}

const char* to_string(SafetyPhase p) {
  switch (p) {
    case SafetyPhase::kNormal:
      return "normal";
    case SafetyPhase::kHold:
      return "hold";
    case SafetyPhase::kDescend:
      return "descend";
  }
  return "unknown";
}

SafetySupervisor::SafetySupervisor(const SafetyOptions& o)
    : o_(o), state_(o.state_timeout), plan_(o.plan_timeout), joints_(o.joints_timeout) {}

SafetyPhase SafetySupervisor::update(Time now, bool plan_exhausted) {
  state_.update(now);
  plan_.update(now, plan_exhausted);
  joints_.update(now);
  const SafetyPhase before = phase_;
  const bool fault = o_.enabled && (state_.active() || plan_.active());
  switch (phase_) {
    case SafetyPhase::kNormal:
      if (fault) {
        phase_ = SafetyPhase::kHold;
        hold_since_ = now;
      }
      break;
    case SafetyPhase::kHold:
      if (!fault) {
        phase_ = SafetyPhase::kNormal;
      } else if ((now - hold_since_).seconds() >= o_.hold_time) {
        phase_ = SafetyPhase::kDescend;
        descend_since_ = now;
      }
      break;
    case SafetyPhase::kDescend:
      break;
  }
  // hold_time 0: straight on to the descent in the same step.
  if (phase_ == SafetyPhase::kHold && o_.hold_time <= 0.0) {
    phase_ = SafetyPhase::kDescend;
    descend_since_ = now;
  }
  changed_ = phase_ != before;
  return phase_;
}

double SafetySupervisor::descent_time(Time now) const {
  return phase_ == SafetyPhase::kDescend ? (now - descend_since_).seconds() : 0.0;
}

}  // namespace amflow::control
