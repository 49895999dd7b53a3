#include "amflow/wbmpc/options.hpp"

#include <cmath>
#include <sstream>

#include "amflow/arm/arm_description.hpp"

namespace amflow::wbmpc {

namespace {

template <class V>
bool check_weights(const V& v, const std::string& name, std::string* why) {
  for (int i = 0; i < v.size(); ++i) {
    if (!(v(i) >= 0.0) || !std::isfinite(v(i))) {
      if (why) {
        std::ostringstream os;
        os << name << "[" << i << "] = " << v(i) << " must be finite and >= 0";
        *why = os.str();
      }
      return false;
    }
  }
  return true;
}

bool check_state_weights(const StateWeights& w, const std::string& prefix, std::string* why) {
  return check_weights(w.ee_position, prefix + ".ee_position", why) &&
         check_weights(w.ee_orientation, prefix + ".ee_orientation", why) &&
         check_weights(w.velocity, prefix + ".velocity", why) &&
         check_weights(w.attitude, prefix + ".attitude", why) &&
         check_weights(w.angular_velocity, prefix + ".angular_velocity", why) &&
         check_weights(w.joints, prefix + ".joints", why);
}

template <class V>
bool check_bounds(const V& lo, const V& hi, const std::string& lo_name, const std::string& hi_name,
                  std::string* why) {
  for (int i = 0; i < lo.size(); ++i) {
    if (std::isnan(lo(i)) || std::isnan(hi(i)) || lo(i) > hi(i)) {
      if (why) {
        std::ostringstream os;
        os << lo_name << "[" << i << "] = " << lo(i) << " > " << hi_name << "[" << i
           << "] = " << hi(i) << " (lower bound above upper bound or NaN)";
        *why = os.str();
      }
      return false;
    }
  }
  return true;
}

bool fail(std::string* why, const std::string& msg) {
  if (why) *why = msg;
  return false;
}

}  // namespace

bool Options::is_valid(std::string* why) const {
  if (horizon <= 0) return fail(why, "horizon = " + std::to_string(horizon) + " must be > 0");
  if (!(dt > 0.0) || !std::isfinite(dt)) return fail(why, "dt = " + std::to_string(dt) + " must be > 0");
  if (!(model.mass > 0.0) || !std::isfinite(model.mass))
    return fail(why, "model.mass = " + std::to_string(model.mass) + " must be > 0");
  for (int i = 0; i < 3; ++i) {
    if (!(model.inertia(i) > 0.0) || !std::isfinite(model.inertia(i)))
      return fail(why, "model.inertia[" + std::to_string(i) + "] must be > 0");
  }
  if (!(model.k_q >= 0.0) || !std::isfinite(model.k_q))
    return fail(why, "model.k_q = " + std::to_string(model.k_q) + " must be >= 0");
  if (!check_state_weights(stage, "stage", why)) return false;
  if (!check_state_weights(terminal, "terminal", why)) return false;
  if (!check_weights(control_weight, "control_weight", why)) return false;
  if (!check_weights(control_rate_weight, "control_rate_weight", why)) return false;
  if (!q_nominal.allFinite()) return fail(why, "q_nominal must be finite");
  if (!check_bounds(x_lower, x_upper, "x_lower", "x_upper", why)) return false;
  if (!check_bounds(u_lower, u_upper, "u_lower", "u_upper", why)) return false;
  if (qp.max_iterations < 1)
    return fail(why, "qp.max_iterations = " + std::to_string(qp.max_iterations) + " must be >= 1");
  if (!(qp.tol_stationarity > 0) || !(qp.tol_feasibility > 0) || !(qp.tol_complementarity > 0))
    return fail(why, "qp.tol_* must be > 0");
  if (!(qp.fraction_to_boundary > 0.0 && qp.fraction_to_boundary < 1.0))
    return fail(why, "qp.fraction_to_boundary must be in (0, 1)");
  if (!(qp.initial_slack > 0.0)) return fail(why, "qp.initial_slack must be > 0");
  if (!(qp.warm_start_floor > 0.0)) return fail(why, "qp.warm_start_floor must be > 0");
  if (qp.early_stop_iterations < 0) return fail(why, "qp.early_stop_iterations must be >= 0");
  if (!(qp.early_stop_violation >= 0.0)) return fail(why, "qp.early_stop_violation must be >= 0");
  if (!(accept_tolerance > 0.0)) return fail(why, "accept_tolerance must be > 0");
  return true;
}

Options Options::with_default_bounds() {
  Options o;
  const auto& arm = arm::default_arm();
  for (int j = 0; j < kNq; ++j) {
    const auto& joint = arm.joints[static_cast<std::size_t>(j)];
    o.x_lower(kIdxQ + j) = joint.lower;
    o.x_upper(kIdxQ + j) = joint.upper;
    o.u_lower(kIdxQref + j) = joint.lower;
    o.u_upper(kIdxQref + j) = joint.upper;
    o.q_nominal(j) = arm.q_nominal[static_cast<std::size_t>(j)];
  }
  o.model.k_q = 1.0 / arm.servo_time_constant;
  // Velocity 2 m/s, tilt 0.35 rad (20 deg), body rates 2 rad/s.
  for (int i = 0; i < 3; ++i) {
    o.x_lower(kIdxV + i) = -2.0;
    o.x_upper(kIdxV + i) = 2.0;
    o.x_lower(kIdxOmega + i) = -2.0;
    o.x_upper(kIdxOmega + i) = 2.0;
  }
  for (int i = 0; i < 2; ++i) {
    o.x_lower(kIdxEta + i) = -0.35;
    o.x_upper(kIdxEta + i) = 0.35;
  }
  // Force beyond gravity: +-15 N horizontally, -30..+30 N vertically; torques +-2 N m.
  o.u_lower.segment<3>(kIdxF) << -15.0, -15.0, -30.0;
  o.u_upper.segment<3>(kIdxF) << 15.0, 15.0, 30.0;
  o.u_lower.segment<3>(kIdxTau).setConstant(-2.0);
  o.u_upper.segment<3>(kIdxTau).setConstant(2.0);
  return o;
}

}  // namespace amflow::wbmpc
