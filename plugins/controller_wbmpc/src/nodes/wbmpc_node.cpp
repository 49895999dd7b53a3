// The controller_wbmpc plugin: a thin node around amflow::wbmpc::WholeBodyMpc.
// Same ports as the IK baseline (controller_ik), so that swapping them is one
// line of YAML.
#include <chrono>
#include <cmath>
#include <memory>
#include <optional>
#include <string>

#include "amflow/arm/arm_description.hpp"
#include "amflow/arm/arm_jacobian.hpp"
#include "amflow/control/blend.hpp"
#include "amflow/control/command_limits.hpp"
#include "amflow/control/safe_reaction.hpp"
#include "amflow/control/safety_node.hpp"
#include "amflow/math/plan_sampling.hpp"
#include "amflow/msgs/all.hpp"
#include "amflow/plugin.hpp"
#include "amflow/wbmpc/fallback.hpp"
#include "amflow/wbmpc/force_observer.hpp"
#include "amflow/wbmpc/whole_body_mpc.hpp"

namespace amflow::wbmpc {

namespace {
template <int N>
Eigen::Matrix<double, N, 1> vec(const std::vector<double>& v) {
  Eigen::Matrix<double, N, 1> out;
  for (int i = 0; i < N; ++i) out(i) = v[static_cast<std::size_t>(i)];
  return out;
}

template <class V>
std::vector<double> as_list(const V& v) {
  return std::vector<double>(v.data(), v.data() + v.size());
}
}  // namespace

class WbmpcNode final : public Node {
 public:
  static void describe(NodeSpec& s) {
    s.doc(
         "Whole-body MPC (paper eqs. mpc_ocp, mpc_dynamics, mpc_stage_cost): state [p, v, eta, "
         "omega, q], control [f, tau, q_ref], EE tracking through whole-body FK, solved by SQP-RTI "
         "with a Riccati interior-point QP. On a QP failure it falls back to the IK baseline's "
         "saturated position and attitude PD toward the MPC's reference, arm held, cross-faded "
         "back when the QP succeeds; guards on the state, plan and joint inputs hold, then "
         "descend (docs/controllers.md); it never publishes a non-finite or out-of-bound command.")
        .default_rate(100.0)
        .input<msgs::BaseState>("state", "base state (p, v world; eta ZYX; omega body)")
        .input<msgs::JointState>("joints", "arm joint encoders, from the base")
        .input<msgs::EePlan>("ee_reference", "EE plan; sampled at t + k dt for stage k")
        .output<msgs::WholeBodyCommand>("command",
                                        "u_0 = [f (world, N, gravity excluded), tau, q_ref]")
        .output<msgs::Scalar>("solve_time",
                              "wall time of prepare + feedback, s (not deterministic: do not "
                              "record it where byte-identical runs matter)",
                              {.unit = "s"})
        .output<msgs::Scalar>("mode",
                              "what flew this step: 0 MPC, 1 QP fallback (PD, or cross-fading), "
                              "2 guard hold, 3 guard descent",
                              {.unit = "1"});
    // The parameters, by subject, in the order `amflow plugins` lists them.
    describe_model_params(s);
    describe_bound_params(s);
    describe_observer_params(s);
    describe_governor_params(s);
    describe_fallback_params(s);
    control::describe_safety_params(s);
  }

  void configure() override {
    state_ = input<msgs::BaseState>("state");
    joints_ = input<msgs::JointState>("joints");
    ref_ = input<msgs::EePlan>("ee_reference");
    cmd_ = output<msgs::WholeBodyCommand>("command");
    solve_time_ = output<msgs::Scalar>("solve_time");

    const Options o = read_options();
    mpc_ = std::make_unique<WholeBodyMpc>(o, arm::default_arm());
    kin_ = std::make_unique<arm::WholeBodyKinematics>(arm::default_arm());
    targets_.assign(static_cast<std::size_t>(o.horizon + 1), math::EeTarget{});
    dt_ = Time::from_seconds(o.dt);
    configure_observers(o);
    configure_fallback(o);
    configure_limits_and_guards(o);
  }

  // One control step: the inputs and the guards first, then the normal law
  // (the MPC, or its QP fallback) where the state allows, the guards'
  // reaction and the held arm over it, and what flew is sent and kept for
  // the next step. The pieces below are in the order they run.
  void step(Time now) override {
    const StepInputs in = read_inputs();
    if (!initialized_ && !ready_to_start(in)) return;
    const double h = step_interval(now);
    const control::GuardStep g =
        control::step_guards(safety_, log(), now, in.state.get(), in.state_ok, in.joints.get(),
                             in.joints_ok, in.plan, plan_);
    if (in.state && !in.state_ok && !in.state->p.allFinite()) ++bad_inputs_;
    const bool fresh_joints = update_joint_state(in, h);
    if (in.state_ok) last_good_ = *in.state;
    // Within the timeout a bad sample changes nothing: the last command stands.
    if (!g.guard && !in.state_ok && guard_blend_.weight() == 0.0) return;
    latch_holds(g);

    NormalLaw law{g.guard ? u_frozen_ : u_applied_, last_gripper_, 0.0};
    if (in.state_ok) {
      run_mpc(now, *in.state, in.joints.get(), fresh_joints, h, &law);
    } else {
      mpc_stale_ = true;  // it restarts from the next good state (start_mpc())
    }
    ControlVector u_cmd = blend_guard_reaction(now, in.state.get(), g, h, &law);
    blend_held_arm(h, &u_cmd);
    keep_applied(u_cmd, law.gripper, in.state_ok, g, h);
    publish_command(now, u_cmd, law.gripper, in);
    if (fresh_joints) {  // the servo-offset observer's previous sample
      prev_q_ = q_last_;
      prev_t_ = now;
    }
    publish_diagnostics(now, law.solve_seconds, in.state_ok, g);
  }

  void stop() override {
    if (!mpc_) return;
    for (int j = 0; j < kNq; ++j)
      set_metric(name() + ".servo_offset[" + std::to_string(j) + "]", offset_(j));
    for (int i = 0; i < 3; ++i)
      set_metric(name() + ".force_disturbance[" + std::to_string(i) + "]",
                 force_obs_->estimate()(i));
    set_metric(name() + ".fallbacks", mpc_->summary().fallback_count);
    set_metric(name() + ".qp_iterations_mean",
               steps_ ? static_cast<double>(qp_iterations_) / static_cast<double>(steps_) : 0.0);
    set_metric(name() + ".bad_inputs", static_cast<double>(bad_inputs_));
    set_metric(name() + ".joint_steps_predicted", static_cast<double>(joints_predicted_));
    set_metric(name() + ".reference_clamped_fraction",
               steps_ ? static_cast<double>(clamped_steps_) / static_cast<double>(steps_) : 0.0);
    set_metric(name() + ".observer_blocked_fraction",
               steps_ ? static_cast<double>(blocked_steps_) / static_cast<double>(steps_) : 0.0);
    set_metric(name() + ".waited_for_estimator", static_cast<double>(waited_unreliable_));
    set_metric(name() + ".fallback_seconds", fallback_seconds_);
    set_metric(name() + ".commands_clamped", static_cast<double>(commands_clamped_));
    control::write_guard_metrics(context(), name() + ".", safety_, hold_seconds_, descend_seconds_);
  }

 private:
  // describe()'s parameters, by subject.

  /// The OCP: horizon, dynamics model, stage and control weights, posture.
  static void describe_model_params(NodeSpec& s) {
    const auto& arm = arm::default_arm();
    const Options d = Options::with_default_bounds();
    s.param("horizon", d.horizon, "shooting intervals N").range(1, 200);
    s.param("dt", d.dt, "interval length").unit("s").range(1e-3, 1.0);
    s.param("mass", 3.9, "total mass m (the simulator's vehicle with arm: ~3.9 kg)")
        .unit("kg")
        .min(0.1);
    s.param("inertia", std::vector<double>{0.055, 0.29, 0.30},
            "diag(Ix, Iy, Iz): the simulator's vehicle with the arm at q0 (MuJoCo's mass matrix "
            "about the base origin gives 0.052, 0.288, 0.302; the same as controller_ik)")
        .unit("kg m^2")
        .size(3)
        .min(1e-4);
    s.param("k_q", 1.0 / arm.servo_time_constant, "joint servo bandwidth k_q").unit("1/s").min(0.0);
    s.param("w_ee_position", as_list(d.stage.ee_position), "Q_p").size(3).min(0.0);
    s.param("w_ee_orientation", as_list(d.stage.ee_orientation), "Q_eta (on log(R_d^T R))")
        .size(3)
        .min(0.0);
    s.param("w_velocity", as_list(d.stage.velocity), "Q_v").size(3).min(0.0);
    s.param("w_attitude", as_list(d.stage.attitude), "Q_B on eta - (0, 0, yaw of the EE reference)")
        .size(3)
        .min(0.0);
    s.param("w_angular_velocity", as_list(d.stage.angular_velocity), "Q_omega").size(3).min(0.0);
    s.param("w_joints", as_list(d.stage.joints), "Q_q on q - q0").size(4).min(0.0);
    s.param("terminal_scale", 1.0, "terminal weights = this x the stage state weights").min(0.0);
    s.param("w_control", as_list(d.control_weight), "R on u - u0 (u0 = hover)").size(10).min(0.0);
    s.param("w_control_rate", as_list(d.control_rate_weight), "R_Delta on u_k - u_{k-1}")
        .size(10)
        .min(0.0);
    s.param("q0", arm.q_nominal, "nominal arm posture q0 (default: the arm description's)")
        .unit("rad")
        .size(4);
  }

  /// The OCP's state and control bounds.
  static void describe_bound_params(NodeSpec& s) {
    const Options d = Options::with_default_bounds();
    s.param("max_velocity", d.x_upper(kIdxV), "bound on |v_i|").unit("m/s").min(0.0);
    s.param("max_tilt", d.x_upper(kIdxEta), "bound on |roll|, |pitch|").unit("rad").range(0.0, 1.5);
    s.param("max_body_rate", d.x_upper(kIdxOmega), "bound on |omega_i|").unit("rad/s").min(0.0);
    s.param("max_force", as_list(d.u_upper.segment<3>(kIdxF)), "bound on |f_i| (gravity excluded)")
        .unit("N")
        .size(3)
        .min(0.0);
    s.param("max_torque", as_list(d.u_upper.segment<3>(kIdxTau)), "bound on |tau_i|")
        .unit("N m")
        .size(3)
        .min(0.0);
  }

  /// Offset-free tracking: the servo-offset and external-force observers.
  static void describe_observer_params(NodeSpec& s) {
    s.param("servo_offset_time_constant", 0.5,
            "offset-free tracking: time constant of the estimate of each joint servo's steady "
            "offset (gravity sag) d, q_ss = q_ref + d, removed from the q_ref sent; 0 turns it off")
        .unit("s")
        .range(0.0, 100.0);
    s.param("servo_offset_from_reference", true,
            "start the servo-offset estimate at the offset the arm holds at its first sample, "
            "position - reference (the servos' reported goal positions, when the joints carry "
            "them): the arm then does not drop by its gravity sag when the controller takes "
            "over; false: start at 0");
    s.param("force_disturbance_time_constant", 1.0,
            "offset-free translation: time constant of the estimate of the external force d on "
            "the base (wind, mass error), m v' = f + d, removed from the f sent; 0 turns it off")
        .unit("s")
        .range(0.0, 100.0);
    s.param("max_force_disturbance", std::vector<double>{6.0, 6.0, 10.0},
            "bound on each component of the estimated external force")
        .unit("N")
        .size(3)
        .min(0.0);
  }

  /// The reference and contact governors (how hard the EE may push).
  static void describe_governor_params(NodeSpec& s) {
    s.param("max_ee_error", 0.02,
            "reference governor: when the plan's current EE position is farther than this from "
            "the measured EE (the stick blocked by the wall, or a jump in the plan), the whole "
            "horizon's plan is shifted toward the EE until it is this far, and the force "
            "observer pauses (a contact force is not wind); bounds how hard the vehicle pushes "
            "into what it touches. 0 turns it off")
        .unit("m")
        .range(0.0, 10.0);
    s.param("contact_aware_observer", true,
            "the force observer adds no push along a direction in which the EE is held back "
            "(it lags its reference by more than contact_ee_error along it and moves slower "
            "than contact_ee_speed along it): against a wall the observed force is the "
            "vehicle's own push, and integrating it winds the push up until the wall's "
            "reaction on the stick tip out-torques the base (the flips in docs/controllers.md); "
            "with it the contact governor (contact_max_ee_error) bounds the plan's lead along "
            "the lag; false: the observer and governor of before, for comparisons");
    s.param("contact_ee_error", 0.003,
            "EE lag (plan's current position minus the measured EE, after the reference "
            "governor) beyond which a still EE counts as held back")
        .unit("m")
        .range(0.0, 1.0);
    s.param("contact_ee_speed", 0.05,
            "EE speed along its lag (low-passed over 0.05 s) below which a lagging EE counts as "
            "held back")
        .unit("m/s")
        .range(0.0, 10.0);
    s.param("contact_max_ee_error", 0.006,
            "with contact_aware_observer: while the EE is held back, the plan's current "
            "position may lead it along the lag by at most this (the reference governor's "
            "max_ee_error, but in contact): bounds the push into the wall to what the base's "
            "torque can hold at the stick tip; 0: only max_ee_error")
        .unit("m")
        .range(0.0, 1.0);
  }

  /// The QP, what flies while it fails, the cross-fades, and fault injection.
  static void describe_fallback_params(NodeSpec& s) {
    const Options d = Options::with_default_bounds();
    s.param("qp_max_iterations", d.qp.max_iterations, "interior-point iterations per RTI step")
        .range(1, 200);
    s.param("qp_tolerance", 1e-6, "QP residual tolerance").range(1e-12, 1.0);
    s.param("fallback", "pd",
            "what flies while the QP fails: pd (the IK baseline's saturated position + attitude "
            "PD toward the MPC's reference, arm held), or shifted (the old fallback: the shifted "
            "previous solution, then hover; no feedback, for comparisons)")
        .choices({"pd", "shifted"});
    s.param("fallback_blend_time", 0.3,
            "cross-fade between the MPC and the QP fallback, both ways (no step in the command "
            "that would excite an oscillation)")
        .unit("s")
        .range(0.0, 10.0);
    s.param("guard_blend_time", 0.3,
            "cross-fade between the normal law and the guards' reaction, both ways (and of the "
            "arm's reference from where silent joints held it back to the MPC's)")
        .unit("s")
        .range(0.0, 10.0);
    s.param("fallback_max_reference_distance", 0.5,
            "the fallback flies to the base pose of the MPC's reference only when it is this "
            "close to the base; else it holds the base where the fallback began")
        .unit("m")
        .range(0.0, 100.0);
    const control::BasePdParams pd;
    s.param("fallback_kp_position", pd.kp_position, "fallback PD position stiffness per unit mass")
        .unit("1/s^2")
        .range(0, 1e3);
    s.param("fallback_kd_position", pd.kd_position, "fallback PD velocity damping per unit mass")
        .unit("1/s")
        .range(0, 1e3);
    s.param("fallback_kp_attitude", pd.kp_attitude,
            "fallback PD attitude stiffness per unit inertia")
        .unit("1/s^2")
        .range(0, 1e4);
    s.param("fallback_kd_attitude", pd.kd_attitude, "fallback PD rate damping per unit inertia")
        .unit("1/s")
        .range(0, 1e3);
    s.param("inject_qp_failure_window", std::vector<double>{0.0, 0.0},
            "fault injection: every QP in [start, end) s is declared failed (the fallback flies); "
            "default empty")
        .unit("s")
        .size(2)
        .min(0.0);
  }

  // configure()'s pieces, in the order it calls them.

  /// The MPC's options from the parameters; throws ConfigError on a q0
  /// outside the joint limits or options the MPC refuses.
  Options read_options() {
    Options o = Options::with_default_bounds();
    o.horizon = param<int>("horizon");
    o.dt = param<double>("dt");
    o.model.mass = param<double>("mass");
    o.model.inertia = vec<3>(param<std::vector<double>>("inertia"));
    o.model.k_q = param<double>("k_q");
    o.stage.ee_position = vec<3>(param<std::vector<double>>("w_ee_position"));
    o.stage.ee_orientation = vec<3>(param<std::vector<double>>("w_ee_orientation"));
    o.stage.velocity = vec<3>(param<std::vector<double>>("w_velocity"));
    o.stage.attitude = vec<3>(param<std::vector<double>>("w_attitude"));
    o.stage.angular_velocity = vec<3>(param<std::vector<double>>("w_angular_velocity"));
    o.stage.joints = vec<4>(param<std::vector<double>>("w_joints"));
    const double ts = param<double>("terminal_scale");
    o.terminal = o.stage;
    for (auto* w : {&o.terminal.ee_position, &o.terminal.ee_orientation, &o.terminal.velocity,
                    &o.terminal.attitude, &o.terminal.angular_velocity})
      *w *= ts;
    o.terminal.joints *= ts;
    o.control_weight = vec<10>(param<std::vector<double>>("w_control"));
    o.control_rate_weight = vec<10>(param<std::vector<double>>("w_control_rate"));
    o.q_nominal = vec<4>(param<std::vector<double>>("q0"));
    const auto& arm = arm::default_arm();
    for (int j = 0; j < kNq; ++j) {
      const auto& jn = arm.joints[static_cast<std::size_t>(j)];
      if (o.q_nominal(j) < jn.lower || o.q_nominal(j) > jn.upper)
        throw ConfigError("q0",
                          "q0[" + std::to_string(j) + "] = " + std::to_string(o.q_nominal(j)) +
                              " rad is outside joint '" + jn.name + "' limits [" +
                              std::to_string(jn.lower) + ", " + std::to_string(jn.upper) + "]");
    }
    read_bounds(o);
    o.qp.max_iterations = param<int>("qp_max_iterations");
    const double tol = param<double>("qp_tolerance");
    o.qp.tol_stationarity = o.qp.tol_feasibility = o.qp.tol_complementarity = tol;
    std::string why;
    if (!o.is_valid(&why)) throw ConfigError(why);
    return o;
  }

  /// The symmetric state and control bounds of the parameters into `o`.
  void read_bounds(Options& o) {
    for (int i = 0; i < 3; ++i) {
      o.x_lower(kIdxV + i) = -param<double>("max_velocity");
      o.x_upper(kIdxV + i) = param<double>("max_velocity");
      o.x_lower(kIdxOmega + i) = -param<double>("max_body_rate");
      o.x_upper(kIdxOmega + i) = param<double>("max_body_rate");
      o.u_lower(kIdxF + i) = -param<std::vector<double>>("max_force")[static_cast<std::size_t>(i)];
      o.u_upper(kIdxF + i) = param<std::vector<double>>("max_force")[static_cast<std::size_t>(i)];
      o.u_lower(kIdxTau + i) =
          -param<std::vector<double>>("max_torque")[static_cast<std::size_t>(i)];
      o.u_upper(kIdxTau + i) =
          param<std::vector<double>>("max_torque")[static_cast<std::size_t>(i)];
    }
    for (int i = 0; i < 2; ++i) {
      o.x_lower(kIdxEta + i) = -param<double>("max_tilt");
      o.x_upper(kIdxEta + i) = param<double>("max_tilt");
    }
  }

  /// The offset-free observers and the governors; throws ConfigError on a
  /// contact governor that would chatter.
  void configure_observers(const Options& o) {
    offset_tau_ = param<double>("servo_offset_time_constant");
    offset_from_reference_ = param<bool>("servo_offset_from_reference");
    max_ee_error_ = param<double>("max_ee_error");
    contact_aware_ = param<bool>("contact_aware_observer");
    contact_ee_error_ = param<double>("contact_ee_error");
    contact_ee_speed_ = param<double>("contact_ee_speed");
    contact_max_ee_error_ = param<double>("contact_max_ee_error");
    // A lead bound at or below the detection threshold would release the
    // EE the step after it clamps it: the rule would chatter.
    if (contact_aware_ && contact_max_ee_error_ > 0 && contact_max_ee_error_ <= contact_ee_error_)
      throw ConfigError(
          "contact_max_ee_error",
          "contact_max_ee_error = " + std::to_string(contact_max_ee_error_) +
              " m must exceed contact_ee_error = " + std::to_string(contact_ee_error_) +
              " m (or be 0: no contact governor), else the contact rule chatters");
    k_q_ = o.model.k_q;
    f_max_ = o.u_upper.segment<3>(kIdxF);
    force_obs_.emplace(o.model.mass, param<double>("force_disturbance_time_constant"),
                       vec<3>(param<std::vector<double>>("max_force_disturbance")));
  }

  /// The QP fallback: its PD, within the MPC's bounds, and the cross-fades.
  void configure_fallback(const Options& o) {
    mode_ = output<msgs::Scalar>("mode");
    pd_fallback_ = param<std::string>("fallback") == "pd";
    blend_time_ = param<double>("fallback_blend_time");
    fb_blend_ = control::Blend(blend_time_);
    guard_blend_ = control::Blend(param<double>("guard_blend_time"));
    arm_blend_ = control::Blend(param<double>("guard_blend_time"));
    max_ref_distance_ = param<double>("fallback_max_reference_distance");
    control::BasePdParams pp;
    pp.mass = o.model.mass;
    pp.inertia = o.model.inertia;
    pp.kp_position = param<double>("fallback_kp_position");
    pp.kd_position = param<double>("fallback_kd_position");
    pp.kp_attitude = param<double>("fallback_kp_attitude");
    pp.kd_attitude = param<double>("fallback_kd_attitude");
    // Norm limits inside the MPC's per-component bounds: the clamp then
    // never turns the PD's force or torque.
    pp.max_force = o.u_upper.segment<3>(kIdxF).cwiseMin(-o.u_lower.segment<3>(kIdxF)).minCoeff();
    pp.max_torque =
        o.u_upper.segment<3>(kIdxTau).cwiseMin(-o.u_lower.segment<3>(kIdxTau)).minCoeff();
    pd_ = control::BasePd(pp);
  }

  /// The last clamp before a command is sent, the guards, the injected QP
  /// failures, and the holds and command before the first step.
  void configure_limits_and_guards(const Options& o) {
    limits_.max_force = f_max_;
    limits_.max_torque = o.u_upper.segment<3>(kIdxTau);
    // q_ref is sent minus the servo-offset estimate (bounded by
    // kMaxServoOffset): a goal past the joint limit by the sag is legitimate.
    for (int j = 0; j < kNq; ++j) {
      q_lower_(j) = o.u_lower(kIdxQref + j) - kMaxServoOffset;
      q_upper_(j) = o.u_upper(kIdxQref + j) + kMaxServoOffset;
    }
    const control::SafetyOptions so = control::read_safety_params(
        param<bool>("guards"), [&](const char* k) { return param<double>(k); });
    std::string why;
    if (!so.is_valid(&why)) throw ConfigError(why);
    safety_ = control::SafetySupervisor(so);
    const auto win = param<std::vector<double>>("inject_qp_failure_window");
    fail_from_ = Time::from_seconds(win[0]);
    fail_until_ = Time::from_seconds(win[1]);
    q_hold_ = q_guard_ = q_arm_hold_ = q_last_ = q_ref_sent_ = o.q_nominal;
    u_applied_ = mpc_->hover_control();
  }

  // The pieces of step(), in the order it runs them.

  /// One step's inputs, read once, and whether each passes the guards' checks.
  struct StepInputs {
    std::shared_ptr<const msgs::BaseState> state;
    std::shared_ptr<const msgs::JointState> joints;
    std::shared_ptr<const msgs::EePlan> plan;
    bool state_ok = false, joints_ok = false;
  };

  StepInputs read_inputs() const {
    StepInputs in{state_.latest(), joints_.latest(), ref_.latest(), false, false};
    in.state_ok = in.state && control::good_state(*in.state);
    in.joints_ok = in.joints && control::good_joints(*in.joints, kNq);
    return in;
  }

  /// Before the first command: whether the inputs can start the controller.
  /// Until they can, nothing is sent and the vehicle keeps its hover command.
  bool ready_to_start(const StepInputs& in) {
    if (!in.state || !in.joints_ok) return false;
    const msgs::BaseState& s = *in.state;
    if (!(s.p.allFinite() && s.v.allFinite() && s.eta.allFinite() && s.omega.allFinite())) {
      ++bad_inputs_;
      return false;  // the estimator sent garbage: hold the last command downstream
    }
    // An estimator that has not initialised yet (LIO's static alignment)
    // flags its state unreliable: do not latch the hold pose or start the
    // MPC from it; the vehicle keeps its hover command until it is ready.
    if (s.flags & msgs::BaseState::kUnreliable) {
      ++waited_unreliable_;
      return false;
    }
    return true;
  }

  /// The time since the last step, s: one dt at the first (or when the
  /// clock did not advance), so that the blends and observers always move.
  double step_interval(Time now) {
    const double h =
        have_stepped_ && now > last_step_ ? (now - last_step_).seconds() : dt_.seconds();
    have_stepped_ = true;
    last_step_ = now;
    return h;
  }

  /// A new encoder sample replaces the joint state; without one (servos
  /// silent, a dropped message) it is predicted with the servo model the
  /// MPC plans with, toward the reference that flew: a stale reading taken
  /// for the present made the MPC push the arm ever harder, then swing it
  /// when the encoders came back. Returns whether the sample was new.
  bool update_joint_state(const StepInputs& in, double h) {
    const bool fresh_joints =
        in.joints_ok && (!have_joint_stamp_ || in.joints->stamp != last_joint_stamp_);
    if (fresh_joints) {
      q_last_ = vec<4>(in.joints->position);
      last_joint_stamp_ = in.joints->stamp;
      have_joint_stamp_ = true;
    } else if (initialized_) {
      q_last_ += (1.0 - std::exp(-k_q_ * h)) * (u_applied_.segment<kNq>(kIdxQref) - q_last_);
      ++joints_predicted_;
    }
    return fresh_joints;
  }

  /// What a guard holds from the step it takes over: the base anchor, the
  /// command that flew and the arm's reference; and the arm alone when the
  /// encoders fall silent. While the arm is held the MPC plans with it held
  /// (base-only tracking), so its plan is what flies and it resumes from the
  /// held arm.
  void latch_holds(const control::GuardStep& g) {
    if (g.guard && !g.was_guard) {
      anchor_ = {last_good_.p, last_good_.eta.z(), last_good_.v, tau_trim_};
      u_frozen_ = u_applied_;
      q_guard_ = u_applied_.segment<kNq>(kIdxQref);
    }
    if (safety_.joints().entered()) q_arm_hold_ = u_applied_.segment<kNq>(kIdxQref);
    if (safety_.hold_arm()) {
      mpc_->set_arm_hold(q_arm_hold_);
    } else {
      mpc_->release_arm();
    }
  }

  /// What the normal law (the MPC, or its QP fallback) asks for this step.
  struct NormalLaw {
    ControlVector u;
    double gripper;
    double solve_seconds = 0.0;  ///< wall time of prepare + feedback
  };

  /// The normal law from a good state: references, observers, one RTI.
  void run_mpc(Time now, const msgs::BaseState& state, const msgs::JointState* joints,
               bool fresh_joints, double h, NormalLaw* law) {
    StateVector x;
    x << state.p, state.v, state.eta, state.omega, q_last_;
    arm::WholeBodyFkDerivatives fk;
    kin_->evaluate(state.p, state.eta, q_last_.data(), &fk);
    update_references_and_observers(now, state, x, fk.position, fresh_joints);
    start_mpc(x, fk, joints);
    load_references(&law->gripper);
    solve_rti(now, state, x, h, law);
  }

  /// The stage targets, governed (sample_references(), limit_push()), and
  /// the observers that must know whether they were: an offset seen while
  /// the plan is clamped is a contact, not a sag or a wind.
  void update_references_and_observers(Time now, const msgs::BaseState& state, const StateVector& x,
                                       const Eigen::Vector3d& ee, bool fresh_joints) {
    bool clamped = sample_references(now, plan_.get(), ee);
    if (clamped) ++clamped_steps_;
    if (fresh_joints) update_servo_offset(now, x.segment<kNq>(kIdxQ), !clamped);
    const Eigen::Vector3d blocked = held_back_direction(now, ee);
    if (blocked.squaredNorm() > 0) {
      ++blocked_steps_;
      if (limit_push(blocked, ee)) clamped = true;
    }
    if (have_sent_) force_obs_->update(now.seconds(), state.v, f_sent_, !clamped, blocked);
  }

  /// The MPC starts from the first good state, where the EE is then held
  /// without a plan; after the state was lost it restarts from the new one.
  void start_mpc(const StateVector& x, const arm::WholeBodyFkDerivatives& fk,
                 const msgs::JointState* joints) {
    if (!initialized_) {
      // At rest before the first command each servo holds its goal, sagged
      // by the load: that is the offset d of q_ss = q_ref + d the observer
      // would otherwise take ~3 time constants to learn, while the arm drops.
      if (offset_tau_ > 0 && offset_from_reference_ &&
          joints->reference.size() == static_cast<std::size_t>(kNq)) {
        const Eigen::Matrix<double, kNq, 1> held = vec<4>(joints->reference);
        if (held.allFinite())
          offset_ =
              (x.segment<kNq>(kIdxQ) - held).cwiseMax(-kMaxServoOffset).cwiseMin(kMaxServoOffset);
      }
      mpc_->initialize(x);
      hold_position_ = fk.position;
      hold_rotation_ = fk.rotation;
      initialized_ = true;
    } else if (mpc_stale_) {
      mpc_->initialize(x);  // its iterate is from before the state was lost
      mpc_->set_previous_control(u_applied_);
    }
    mpc_stale_ = false;
  }

  /// Stage k tracks the plan at now + k dt; without a plan, hold the EE
  /// where it was when the controller started. The gripper follows the
  /// current stage's target.
  void load_references(double* gripper) {
    for (int k = 0; k <= mpc_->horizon(); ++k) {
      const math::EeTarget& t = targets_[static_cast<std::size_t>(k)];
      if (t.valid) {
        mpc_->set_reference(k, t.position, t.orientation.toRotationMatrix());
        if (k == 0) *gripper = t.gripper_width;
      } else {
        mpc_->set_reference(k, hold_position_, hold_rotation_);
      }
    }
  }

  /// One SQP-RTI iteration (prepare + feedback, timed; advance), and the
  /// PD fallback cross-faded over it when its QP fails.
  void solve_rti(Time now, const msgs::BaseState& state, const StateVector& x, double h,
                 NormalLaw* law) {
    mpc_->set_forced_failure(now >= fail_from_ && now < fail_until_);
    const auto w0 = std::chrono::steady_clock::now();
    mpc_->prepare();
    const ControlVector& u = mpc_->feedback(x);
    law->solve_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
    mpc_->advance();
    ++steps_;
    qp_iterations_ += mpc_->summary().qp.iterations;
    const bool qp_failed = mpc_->summary().status != MpcStatus::kOk;
    if (qp_failed) fallback_seconds_ += h;
    law->u = u;
    if (pd_fallback_) blend_pd_fallback(now, state, x, u, qp_failed, h, &law->u);
  }

  /// The PD fallback: from a QP failure on, the base flies with the IK
  /// baseline's PD toward the MPC's reference, the arm held; cross-faded in
  /// and back out over fallback_blend_time. Overwrites *u_normal while it
  /// has any weight.
  void blend_pd_fallback(Time now, const msgs::BaseState& state, const StateVector& x,
                         const ControlVector& u, bool qp_failed, double h,
                         ControlVector* u_normal) {
    if (qp_failed && fb_blend_.weight() == 0.0) {
      // The arm stays at the reference it had; the base flies to where
      // that arm reaches the MPC's reference.
      q_hold_ = u_applied_.segment<kNq>(kIdxQref);
      fb_hold_ = {state.p, state.eta.z()};
      base_T_ee_hold_ = arm::forward_kinematics(arm::default_arm(), q_hold_.data());
      log().info("QP failed at t = ", now.seconds(), " s (", mpc_->summary().brief_report(),
                 "): PD fallback");
    }
    const bool was_fb = fb_blend_.weight() > 0.0;
    fb_blend_.update(qp_failed, h);
    if (mpc_->summary().status == MpcStatus::kFallbackHover) fb_blend_.set(1.0);
    if (fb_blend_.weight() > 0.0) {
      const FallbackControl fb = fallback_control(pd_, x, mpc_->reference(0), base_T_ee_hold_,
                                                  q_hold_, fb_hold_, max_ref_distance_);
      *u_normal = fb_blend_.mix(ControlVector(u), fb.u);
    } else if (was_fb) {
      log().info("QP fallback: back on the MPC at t = ", now.seconds(), " s");
    }
  }

  /// The guards' reaction cross-faded over the normal law: the safe wrench
  /// (hold the anchor, then descend) from the freshest state it may use, the
  /// arm at its reference when the guard began, the gripper as it was.
  ControlVector blend_guard_reaction(Time now, const msgs::BaseState* state,
                                     const control::GuardStep& g, double h, NormalLaw* law) {
    guard_blend_.update(g.guard, h);
    ControlVector u_cmd = law->u;
    if (guard_blend_.weight() > 0.0) {
      const control::StateUse use = control::state_use(safety_.state(), state);
      const msgs::BaseState& s = state && use != control::StateUse::kNone ? *state : last_good_;
      const control::BaseWrench w = control::safe_wrench(
          pd_, use, s, anchor_, g.phase, safety_.descent_time(now), safety_.options());
      ControlVector us;
      us << w.f, w.tau, q_guard_;
      u_cmd = guard_blend_.mix(law->u, us);
      law->gripper = last_gripper_;
    }
    return u_cmd;
  }

  /// The held arm: at once when the encoders fall silent (the MPC is pinned
  /// there too), faded back to the MPC's reference over guard_blend_time
  /// when they answer again.
  void blend_held_arm(double h, ControlVector* u_cmd) {
    arm_blend_.update(safety_.hold_arm(), h);
    if (safety_.hold_arm()) arm_blend_.set(1.0);
    if (arm_blend_.weight() > 0.0)
      u_cmd->segment<kNq>(kIdxQref) =
          arm_blend_.mix(Eigen::Matrix<double, kNq, 1>(u_cmd->segment<kNq>(kIdxQref)), q_arm_hold_);
  }

  /// What flew is the next step's starting point: the guards' metrics, the
  /// command a guard or the predicted arm starts from, the torque trim, and
  /// the MPC's rate penalty.
  void keep_applied(const ControlVector& u_cmd, double gripper, bool state_ok,
                    const control::GuardStep& g, double h) {
    if (g.phase == control::SafetyPhase::kHold) hold_seconds_ += h;
    if (g.phase == control::SafetyPhase::kDescend) descend_seconds_ += h;
    u_applied_ = u_cmd;
    if (state_ok && !g.guard) control::update_trim(tau_trim_, u_cmd.segment<3>(kIdxTau), h);
    // The rate penalty starts from what flew, not from the MPC's own output.
    mpc_->set_previous_control(u_cmd);
    last_gripper_ = gripper;
  }

  /// Sends u_cmd as the vehicle needs it: less the observed external force
  /// and servo offset, clamped to the command limits (a non-finite value
  /// falls back to the last reference sent); the force observer learns what
  /// was sent.
  void publish_command(Time now, const ControlVector& u_cmd, double gripper, const StepInputs& in) {
    auto c = cmd_.loan();
    c->stamp = now;
    // The MPC plans with m v' = f; the vehicle obeys m v' = f + d.
    Eigen::Vector3d f = u_cmd.segment<3>(kIdxF) - force_obs_->estimate();
    Eigen::Vector3d tau = u_cmd.segment<3>(kIdxTau);
    // The MPC plans with an ideal servo; the real one settles at q_ref + d.
    Eigen::Matrix<double, kNq, 1> q = u_cmd.segment<kNq>(kIdxQref) - offset_;
    const Eigen::Matrix<double, kNq, 1> q_safe = q_ref_sent_;
    if (control::clamp_command(f, tau, q.data(), q_safe.data(), q_lower_.data(), q_upper_.data(),
                               kNq, limits_))
      ++commands_clamped_;
    f_sent_ = f;
    q_ref_sent_ = q;
    if (!have_sent_ && in.state_ok) force_obs_->update(now.seconds(), in.state->v, f_sent_);
    force_obs_->set_last_force(f_sent_);
    c->f = f_sent_;
    c->tau = tau;
    c->q_ref.resize(kNq);  // capacity kept by the pool after the first loans
    for (int j = 0; j < kNq; ++j) c->q_ref[static_cast<std::size_t>(j)] = q_ref_sent_(j);
    have_sent_ = true;
    c->gripper_width = std::isfinite(gripper) ? gripper : 0.0;
    cmd_.publish(std::move(c));
  }

  /// The solve time (wall clock) and what flew, where they are connected.
  void publish_diagnostics(Time now, double solve, bool state_ok, const control::GuardStep& g) {
    if (solve_time_.connected() && state_ok) {
      auto st = solve_time_.loan();
      st->stamp = now;
      st->value = solve;
      solve_time_.publish(std::move(st));
    }
    if (mode_.connected()) {
      auto m = mode_.loan();
      m->stamp = now;
      m->value = g.phase == control::SafetyPhase::kDescend ? 3.0
                 : g.guard                                 ? 2.0
                 : fb_blend_.weight() > 0.0                ? 1.0
                                                           : 0.0;
      mode_.publish(std::move(m));
    }
  }

  // The governors and observers that the step's pieces use.
  /// Samples the plan for every stage into targets_ (invalid: no plan yet).
  /// Reference governor: if the current stage's target is farther than
  /// max_ee_error_ from the measured EE position, shifts every stage's
  /// position by the same vector so that it is exactly that far (the plan
  /// keeps its shape and velocities). Returns whether it shifted.
  bool sample_references(Time now, const msgs::EePlan* plan, const Eigen::Vector3d& ee) {
    for (int k = 0; k <= mpc_->horizon(); ++k)
      targets_[static_cast<std::size_t>(k)] =
          plan ? math::sample_plan(*plan, Time{now.ns + k * dt_.ns}) : math::EeTarget{};
    if (max_ee_error_ <= 0 || !targets_.front().valid) return false;
    const Eigen::Vector3d e = targets_.front().position - ee;
    const double n = e.norm();
    if (!(n > max_ee_error_)) return false;
    const Eigen::Vector3d shift = e * (1.0 - max_ee_error_ / n);
    for (math::EeTarget& t : targets_)
      if (t.valid) t.position -= shift;
    return true;
  }

  /// The direction (unit, world) in which the EE is held back, or zero:
  /// the EE lags the current stage's target (already governed) by more than
  /// contact_ee_error_ and its low-passed velocity along that lag is below
  /// contact_ee_speed_. Statically a contact and an unlearned wind look the
  /// same at the base; the difference is that the observer, once it has
  /// learned a wind, closes the lag, while against a wall the lag stays
  /// whatever it adds. So a still, lagging EE gets no added push from the
  /// observer; a moving one (a gust, a plan in motion) keeps the full one.
  Eigen::Vector3d held_back_direction(Time now, const Eigen::Vector3d& ee) {
    Eigen::Vector3d none = Eigen::Vector3d::Zero();
    if (have_ee_) {
      const double h = (now - ee_t_).seconds();
      if (h > 0) {
        const double a = 1.0 - std::exp(-h / kEeVelocityTimeConstant);
        ee_velocity_ += a * ((ee - ee_last_) / h - ee_velocity_);
      }
    }
    ee_last_ = ee;
    ee_t_ = now;
    const bool had_ee = have_ee_;
    have_ee_ = true;
    if (!contact_aware_ || !had_ee || !targets_.front().valid) return none;
    const Eigen::Vector3d e = targets_.front().position - ee;
    const double n = e.norm();
    if (!(n > contact_ee_error_) || !std::isfinite(n)) return none;
    const Eigen::Vector3d dir = e / n;
    if (!(std::abs(ee_velocity_.dot(dir)) < contact_ee_speed_)) return none;
    return dir;
  }

  /// Contact governor: with the EE held back along dir, shifts every stage's
  /// target back along dir so that the current one leads the EE by at most
  /// contact_max_ee_error_ along it (across it the plan is kept: the stick
  /// may slide on the face toward the hole). The MPC's push into what holds
  /// the EE is then ~ its EE stiffness x that lead (~4 N at 6 mm), not x the
  /// governor's 2 cm (11 N, more than the 2 N m of pitch torque can hold
  /// at the stick tip's lever: indoor seed 593). Returns whether it shifted.
  bool limit_push(const Eigen::Vector3d& dir, const Eigen::Vector3d& ee) {
    if (!(contact_max_ee_error_ > 0)) return false;
    const double lead = (targets_.front().position - ee).dot(dir);
    if (!(lead > contact_max_ee_error_)) return false;
    const Eigen::Vector3d shift = (lead - contact_max_ee_error_) * dir;
    for (math::EeTarget& t : targets_)
      if (t.valid) t.position -= shift;
    return true;
  }

  static constexpr double kEeVelocityTimeConstant = 0.05;  // s
  /// A sag beyond 0.3 rad is a stuck or colliding joint, not a steady offset.
  static constexpr double kMaxServoOffset = 0.3;
  /// Disturbance observer of the servo model q' = k_q (q_ref + d - q): each
  /// step's observed d (from the last q, the q_ref sent and the new q)
  /// through a first-order low-pass.
  void update_servo_offset(Time now, const Eigen::Matrix<double, kNq, 1>& q, bool integrate) {
    if (offset_tau_ <= 0 || !have_sent_) return;
    const double h = (now - prev_t_).seconds();
    if (h <= 0 || !integrate) return;
    const double a = 1.0 - std::exp(-k_q_ * h);  // exact ZOH step of the servo
    const Eigen::Matrix<double, kNq, 1> d_obs = (q - prev_q_) / a - q_ref_sent_ + prev_q_;
    const double beta = 1.0 - std::exp(-h / offset_tau_);
    offset_ += beta * (d_obs - offset_);
    offset_ = offset_.cwiseMax(-kMaxServoOffset).cwiseMin(kMaxServoOffset);
  }

  Input<msgs::BaseState> state_;
  Input<msgs::JointState> joints_;
  Input<msgs::EePlan> ref_;
  Output<msgs::WholeBodyCommand> cmd_;
  Output<msgs::Scalar> solve_time_;
  std::unique_ptr<WholeBodyMpc> mpc_;
  std::unique_ptr<arm::WholeBodyKinematics> kin_;
  Time dt_;
  bool initialized_ = false;
  Eigen::Vector3d hold_position_ = Eigen::Vector3d::Zero();
  Eigen::Matrix3d hold_rotation_ = Eigen::Matrix3d::Identity();
  double last_gripper_ = 0.02;
  double offset_tau_ = 0.5, k_q_ = 12.5;
  bool offset_from_reference_ = true;
  double max_ee_error_ = 0.02;
  std::vector<math::EeTarget> targets_;  // one per stage, sized at configure
  std::int64_t clamped_steps_ = 0, blocked_steps_ = 0;
  bool contact_aware_ = true, have_ee_ = false;
  double contact_ee_error_ = 0.003, contact_ee_speed_ = 0.05, contact_max_ee_error_ = 0.006;
  Eigen::Vector3d ee_last_ = Eigen::Vector3d::Zero(), ee_velocity_ = Eigen::Vector3d::Zero();
  Time ee_t_;
  Eigen::Matrix<double, kNq, 1> offset_ = Eigen::Matrix<double, kNq, 1>::Zero();
  Eigen::Matrix<double, kNq, 1> q_ref_sent_ = Eigen::Matrix<double, kNq, 1>::Zero();
  Eigen::Matrix<double, kNq, 1> prev_q_ = Eigen::Matrix<double, kNq, 1>::Zero();
  Time prev_t_;
  Time last_joint_stamp_;
  bool have_joint_stamp_ = false;
  std::uint64_t joints_predicted_ = 0;
  std::optional<ForceDisturbanceObserver> force_obs_;
  Eigen::Vector3d f_sent_ = Eigen::Vector3d::Zero(), f_max_ = Eigen::Vector3d::Constant(15.0);
  bool have_sent_ = false;
  std::uint64_t steps_ = 0, qp_iterations_ = 0, bad_inputs_ = 0, waited_unreliable_ = 0;
  // Fallback and guards.
  Output<msgs::Scalar> mode_;
  bool pd_fallback_ = true, have_stepped_ = false, mpc_stale_ = false;
  double blend_time_ = 0.3, max_ref_distance_ = 0.5;
  control::Blend fb_blend_, guard_blend_, arm_blend_;
  control::BasePd pd_;
  control::CommandLimits limits_;
  control::SafetySupervisor safety_;
  control::HoldAnchor anchor_;
  control::LevelPose fb_hold_;
  Eigen::Isometry3d base_T_ee_hold_ = Eigen::Isometry3d::Identity();
  Eigen::Matrix<double, kNq, 1> q_lower_, q_upper_, q_hold_, q_guard_, q_arm_hold_, q_last_;
  ControlVector u_applied_ = ControlVector::Zero(), u_frozen_ = ControlVector::Zero();
  msgs::BaseState last_good_;
  std::shared_ptr<const msgs::EePlan> plan_;  // the last good (finite) plan
  Eigen::Vector3d tau_trim_ = Eigen::Vector3d::Zero();
  Time last_step_, fail_from_, fail_until_;
  double fallback_seconds_ = 0.0, hold_seconds_ = 0.0, descend_seconds_ = 0.0;
  std::uint64_t commands_clamped_ = 0;
};

}  // namespace amflow::wbmpc

AMFLOW_PLUGIN(controller_wbmpc, "0.1.0", amflow::node_type<amflow::wbmpc::WbmpcNode>("wbmpc"));
