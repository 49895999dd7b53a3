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
#include "amflow/math/plan_sampling.hpp"
#include "amflow/msgs/all.hpp"
#include "amflow/plugin.hpp"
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
}  // namespace

class WbmpcNode final : public Node {
 public:
  static void describe(NodeSpec& s) {
    const auto& arm = arm::default_arm();
    const Options d = Options::with_default_bounds();
    auto list = [](const auto& v) { return std::vector<double>(v.data(), v.data() + v.size()); };
    s.doc(
         "Whole-body MPC (paper eqs. mpc_ocp, mpc_dynamics, mpc_stage_cost): state [p, v, eta, "
         "omega, q], control [f, tau, q_ref], EE tracking through whole-body FK, solved by SQP-RTI "
         "with a Riccati interior-point QP. On a QP failure it falls back (shifted previous "
         "solution, then hover) and counts it; it never publishes a non-finite command.")
        .default_rate(100.0)
        .input<msgs::BaseState>("state", "base state (p, v world; eta ZYX; omega body)")
        .input<msgs::JointState>("joints", "arm joint encoders, from the base")
        .input<msgs::EePlan>("ee_reference", "EE plan; sampled at t + k dt for stage k")
        .output<msgs::WholeBodyCommand>("command",
                                        "u_0 = [f (world, N, gravity excluded), tau, q_ref]")
        .output<msgs::Scalar>("solve_time",
                              "wall time of prepare + feedback, s (not deterministic: do not "
                              "record it where byte-identical runs matter)");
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
    s.param("w_ee_position", list(d.stage.ee_position), "Q_p").size(3).min(0.0);
    s.param("w_ee_orientation", list(d.stage.ee_orientation), "Q_eta (on log(R_d^T R))")
        .size(3)
        .min(0.0);
    s.param("w_velocity", list(d.stage.velocity), "Q_v").size(3).min(0.0);
    s.param("w_attitude", list(d.stage.attitude), "Q_B on eta - (0, 0, yaw of the EE reference)")
        .size(3)
        .min(0.0);
    s.param("w_angular_velocity", list(d.stage.angular_velocity), "Q_omega").size(3).min(0.0);
    s.param("w_joints", list(d.stage.joints), "Q_q on q - q0").size(4).min(0.0);
    s.param("terminal_scale", 1.0, "terminal weights = this x the stage state weights").min(0.0);
    s.param("w_control", list(d.control_weight), "R on u - u0 (u0 = hover)").size(10).min(0.0);
    s.param("w_control_rate", list(d.control_rate_weight), "R_Delta on u_k - u_{k-1}")
        .size(10)
        .min(0.0);
    s.param("q0", arm.q_nominal, "nominal arm posture q0 (default: the arm description's)")
        .unit("rad")
        .size(4);
    s.param("max_velocity", d.x_upper(kIdxV), "bound on |v_i|").unit("m/s").min(0.0);
    s.param("max_tilt", d.x_upper(kIdxEta), "bound on |roll|, |pitch|").unit("rad").range(0.0, 1.5);
    s.param("max_body_rate", d.x_upper(kIdxOmega), "bound on |omega_i|").unit("rad/s").min(0.0);
    s.param("max_force", list(d.u_upper.segment<3>(kIdxF)), "bound on |f_i| (gravity excluded)")
        .unit("N")
        .size(3)
        .min(0.0);
    s.param("max_torque", list(d.u_upper.segment<3>(kIdxTau)), "bound on |tau_i|")
        .unit("N m")
        .size(3)
        .min(0.0);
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
    s.param("max_ee_error", 0.02,
            "reference governor: when the plan's current EE position is farther than this from "
            "the measured EE (the stick blocked by the wall, or a jump in the plan), the whole "
            "horizon's plan is shifted toward the EE until it is this far, and the force "
            "observer pauses (a contact force is not wind); bounds how hard the vehicle pushes "
            "into what it touches. 0 turns it off")
        .unit("m")
        .range(0.0, 10.0);
    s.param("qp_max_iterations", d.qp.max_iterations, "interior-point iterations per RTI step")
        .range(1, 200);
    s.param("qp_tolerance", 1e-6, "QP residual tolerance").range(1e-12, 1.0);
  }

  void configure() override {
    state_ = input<msgs::BaseState>("state");
    joints_ = input<msgs::JointState>("joints");
    ref_ = input<msgs::EePlan>("ee_reference");
    cmd_ = output<msgs::WholeBodyCommand>("command");
    solve_time_ = output<msgs::Scalar>("solve_time");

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
    o.qp.max_iterations = param<int>("qp_max_iterations");
    const double tol = param<double>("qp_tolerance");
    o.qp.tol_stationarity = o.qp.tol_feasibility = o.qp.tol_complementarity = tol;
    std::string why;
    if (!o.is_valid(&why)) throw ConfigError(why);
    mpc_ = std::make_unique<WholeBodyMpc>(o, arm);
    kin_ = std::make_unique<arm::WholeBodyKinematics>(arm);
    targets_.assign(static_cast<std::size_t>(o.horizon + 1), math::EeTarget{});
    dt_ = Time::from_seconds(o.dt);
    offset_tau_ = param<double>("servo_offset_time_constant");
    offset_from_reference_ = param<bool>("servo_offset_from_reference");
    max_ee_error_ = param<double>("max_ee_error");
    k_q_ = o.model.k_q;
    f_max_ = o.u_upper.segment<3>(kIdxF);
    force_obs_.emplace(o.model.mass, param<double>("force_disturbance_time_constant"),
                       vec<3>(param<std::vector<double>>("max_force_disturbance")));
  }

  void step(Time now) override {
    const auto state = state_.latest();
    const auto joints = joints_.latest();
    if (!state || !joints || joints->position.size() != static_cast<std::size_t>(kNq)) return;
    StateVector x;
    x << state->p, state->v, state->eta, state->omega, vec<4>(joints->position);
    if (!x.allFinite()) {
      ++bad_inputs_;
      return;  // the estimator sent garbage: hold the last command downstream
    }
    // An estimator that has not initialised yet (LIO's static alignment)
    // flags its state unreliable: do not latch the hold pose or start the
    // MPC from it; the vehicle keeps its hover command until it is ready.
    if (!initialized_ && (state->flags & msgs::BaseState::kUnreliable)) {
      ++waited_unreliable_;
      return;
    }
    // Stage k tracks the plan at now + k dt; without a plan, hold the EE
    // where it was when the controller started.
    arm::WholeBodyFkDerivatives fk;
    kin_->evaluate(state->p, state->eta, joints->position.data(), &fk);
    const auto plan = ref_.latest();
    const bool clamped = sample_references(now, plan.get(), fk.position);
    if (clamped) ++clamped_steps_;
    update_servo_offset(now, x.segment<kNq>(kIdxQ), !clamped);
    if (have_sent_) force_obs_->update(now.seconds(), state->v, f_sent_, !clamped);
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
    }
    double gripper = last_gripper_;
    for (int k = 0; k <= mpc_->horizon(); ++k) {
      const math::EeTarget& t = targets_[static_cast<std::size_t>(k)];
      if (t.valid) {
        mpc_->set_reference(k, t.position, t.orientation.toRotationMatrix());
        if (k == 0) gripper = t.gripper_width;
      } else {
        mpc_->set_reference(k, hold_position_, hold_rotation_);
      }
    }
    const auto w0 = std::chrono::steady_clock::now();
    mpc_->prepare();
    const ControlVector& u = mpc_->feedback(x);
    const double solve =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
    mpc_->advance();
    ++steps_;
    qp_iterations_ += mpc_->summary().qp.iterations;
    last_gripper_ = gripper;
    auto c = cmd_.loan();
    c->stamp = now;
    // The MPC plans with m v' = f; the vehicle obeys m v' = f + d.
    f_sent_ = (u.segment<3>(kIdxF) - force_obs_->estimate()).cwiseMax(-f_max_).cwiseMin(f_max_);
    if (!have_sent_) force_obs_->update(now.seconds(), state->v, f_sent_);
    force_obs_->set_last_force(f_sent_);
    c->f = f_sent_;
    c->tau = u.segment<3>(kIdxTau);
    c->q_ref.resize(kNq);  // capacity kept by the pool after the first loans
    // The MPC plans with an ideal servo; the real one settles at q_ref + d.
    for (int j = 0; j < kNq; ++j) {
      q_ref_sent_(j) = u(kIdxQref + j) - offset_(j);
      c->q_ref[static_cast<std::size_t>(j)] = q_ref_sent_(j);
    }
    have_sent_ = true;
    prev_q_ = x.segment<kNq>(kIdxQ);
    prev_t_ = now;
    c->gripper_width = gripper;
    cmd_.publish(std::move(c));
    if (solve_time_.connected()) {
      auto st = solve_time_.loan();
      st->stamp = now;
      st->value = solve;
      solve_time_.publish(std::move(st));
    }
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
    set_metric(name() + ".reference_clamped_fraction",
               steps_ ? static_cast<double>(clamped_steps_) / static_cast<double>(steps_) : 0.0);
    set_metric(name() + ".waited_for_estimator", static_cast<double>(waited_unreliable_));
  }

 private:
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
  std::int64_t clamped_steps_ = 0;
  Eigen::Matrix<double, kNq, 1> offset_ = Eigen::Matrix<double, kNq, 1>::Zero();
  Eigen::Matrix<double, kNq, 1> q_ref_sent_ = Eigen::Matrix<double, kNq, 1>::Zero();
  Eigen::Matrix<double, kNq, 1> prev_q_ = Eigen::Matrix<double, kNq, 1>::Zero();
  Time prev_t_;
  std::optional<ForceDisturbanceObserver> force_obs_;
  Eigen::Vector3d f_sent_ = Eigen::Vector3d::Zero(), f_max_ = Eigen::Vector3d::Constant(15.0);
  bool have_sent_ = false;
  std::uint64_t steps_ = 0, qp_iterations_ = 0, bad_inputs_ = 0, waited_unreliable_ = 0;
};

}  // namespace amflow::wbmpc

AMFLOW_PLUGIN(controller_wbmpc, "0.1.0", amflow::node_type<amflow::wbmpc::WbmpcNode>("wbmpc"));
