// The controller_ik plugin: the decoupled IK baseline the paper compares its
// whole-body MPC against (ik_controller), and a base pose hold with the arm
// at its nominal posture (base_hold). Same ports as the MPC node, so swapping
// controllers is one YAML line. The control laws live in dls_ik and
// common_control (base_pd, the guards shared with the MPC).
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>

#include "amflow/arm/arm_description.hpp"
#include "amflow/control/base_pd.hpp"
#include "amflow/control/blend.hpp"
#include "amflow/control/command_limits.hpp"
#include "amflow/control/safe_reaction.hpp"
#include "amflow/control/safety_node.hpp"
#include "amflow/math/plan_sampling.hpp"
#include "amflow/math/rotation.hpp"
#include "amflow/msgs/all.hpp"
#include "amflow/plugin.hpp"
#include "dls_ik.hpp"
#include "joint_reference.hpp"

namespace amflow::ik {

using control::base_target_for_ee;
using control::BasePd;
using control::BasePdParams;
using control::BaseWrench;
using control::LevelPose;

namespace {

constexpr int kMaxDof = arm::kMaxJacobianDof;

// Parameters shared by both nodes: the vehicle model and the base PD.
void describe_base_pd(NodeSpec& s) {
  const BasePdParams d;
  s.param("mass", d.mass,
          "total mass (vehicle + arm + gripper + stick); the default is the sim_mujoco "
          "model's total mass (3.914 kg: 3.2 kg base link + 0.6 kg arm + EE parts)")
      .unit("kg")
      .range(0.1, 100.0);
  s.param("inertia", std::vector<double>{d.inertia.x(), d.inertia.y(), d.inertia.z()},
          "principal inertia about the COM, body frame; default: the sim's base link "
          "(0.035, 0.035, 0.064) plus the arm's link and EE masses at q_nominal as point masses "
          "about the balanced COM; MuJoCo's mass matrix at the start pose gives 0.052, 0.288, "
          "0.302 about the base origin")
      .unit("kg m^2")
      .size(3);
  s.param("kp_position", d.kp_position, "position stiffness per unit mass")
      .unit("1/s^2")
      .range(0, 1e3);
  s.param("kd_position", d.kd_position, "velocity damping per unit mass").unit("1/s").range(0, 1e3);
  s.param("kp_attitude", d.kp_attitude, "attitude stiffness per unit inertia")
      .unit("1/s^2")
      .range(0, 1e4);
  s.param("kd_attitude", d.kd_attitude, "angular-rate damping per unit inertia")
      .unit("1/s")
      .range(0, 1e3);
  s.param("max_force", d.max_force, "norm limit of f (world, gravity excluded)")
      .unit("N")
      .range(0.0, 1e3);
  s.param("max_torque", d.max_torque, "norm limit of tau (body)").unit("N m").range(0.0, 1e3);
  s.param("q0", arm::default_arm().q_nominal,
          "nominal arm posture (default: default_arm().q_nominal)")
      .unit("rad")
      .size(static_cast<std::size_t>(arm::default_arm().dof()));
}

std::array<double, kMaxDof> to_array(const std::vector<double>& v) {
  std::array<double, kMaxDof> a{};
  std::copy_n(v.begin(), std::min<std::size_t>(v.size(), kMaxDof), a.begin());
  return a;
}

bool finite(const BaseWrench& w) { return w.f.allFinite() && w.tau.allFinite(); }

}  // namespace

/// Base of both nodes: reads the parameters describe_base_pd declared.
class PdNode : public Node {
 protected:
  BasePdParams read_base_pd() const {
    BasePdParams p;
    p.mass = param<double>("mass");
    const auto I = param<std::vector<double>>("inertia");
    for (double v : I)
      if (!(v > 0)) throw ConfigError("inertia", "inertia: every component must be > 0 kg m^2");
    p.inertia = {I[0], I[1], I[2]};
    p.kp_position = param<double>("kp_position");
    p.kd_position = param<double>("kd_position");
    p.kp_attitude = param<double>("kp_attitude");
    p.kd_attitude = param<double>("kd_attitude");
    p.max_force = param<double>("max_force");
    p.max_torque = param<double>("max_torque");
    return p;
  }
};

/// The decoupled IK baseline: base PD to the pose from which the arm reaches
/// the EE reference in q0; arm joints from DLS IK on the measured base pose.
class IkController final : public PdNode {
 public:
  static void describe(NodeSpec& s) {
    s.doc(
         "Decoupled IK baseline: samples the EE plan, flies the level base (yaw following the "
         "EE reference) to where the arm reaches the target in its nominal posture q0 (saturated "
         "position and attitude PD), and sets the arm joints by damped-least-squares IK on the "
         "measured base pose (joint limits, rate limit). Without a plan it holds the first "
         "measured pose with the arm at q0. Guards on the state, plan and joint inputs hold, then "
         "descend, as the MPC's (docs/controllers.md, \"Guards\").")
        .default_rate(200.0)
        .input<msgs::BaseState>("state", "base state (p, v world; eta ZYX; omega body)")
        .input<msgs::JointState>("joints", "arm joint encoders, from the base")
        .input<msgs::EePlan>("ee_reference", "EE plan (world_T_ee targets)")
        .output<msgs::WholeBodyCommand>("command", "u = [f (world), tau (body), q_ref]");
    describe_base_pd(s);
    control::describe_safety_params(s);
    s.param("guard_blend_time", 0.3,
            "cross-fade between the normal law and the guards' reaction, both ways")
        .unit("s")
        .range(0.0, 10.0);
    const DlsIkOptions d;
    s.param("ik_damping", d.damping, "DLS damping lambda").range(1e-6, 10.0);
    s.param("ik_iterations", d.iterations, "DLS steps per control step").range(1, 50);
    s.param("ik_position_weight", d.position_weight, "weight of the EE position residual")
        .unit("1/m")
        .range(0.0, 1e3);
    s.param("ik_orientation_weight", d.orientation_weight,
            "weight of the EE orientation residual (log map)")
        .unit("1/rad")
        .range(0.0, 1e3);
    s.param("ik_posture_weight", d.posture_weight, "weight pulling q towards q0")
        .unit("1/rad")
        .range(0.0, 1e3);
    s.param("max_joint_speed", 3.0,
            "rate limit of q_ref (default: the servos' max_velocity in default_arm())")
        .unit("rad/s")
        .range(0.01, 100.0);
    s.param("joint_integral_gain", 2.0,
            "integral action on q_ref - q_measured that cancels the servos' steady sag under "
            "gravity (0: off)")
        .unit("1/s")
        .range(0.0, 50.0);
    s.param("max_joint_offset", 0.15, "anti-windup limit of that integral offset per joint")
        .unit("rad")
        .range(0.0, 1.0);
    s.param("velocity_feedforward", true,
            "feed the base target's velocity (central difference of the sampled plan) forward");
  }

  void configure() override {
    state_ = input<msgs::BaseState>("state");
    joints_ = input<msgs::JointState>("joints");
    ref_ = input<msgs::EePlan>("ee_reference");
    cmd_ = output<msgs::WholeBodyCommand>("command");
    pd_ = BasePd(read_base_pd());
    const arm::ArmDescription& arm = arm::default_arm();
    dof_ = arm.dof();
    const auto q0 = param<std::vector<double>>("q0");
    DlsIkOptions o;
    o.damping = param<double>("ik_damping");
    o.iterations = param<int>("ik_iterations");
    o.position_weight = param<double>("ik_position_weight");
    o.orientation_weight = param<double>("ik_orientation_weight");
    o.posture_weight = param<double>("ik_posture_weight");
    ik_.emplace(arm, q0, o);
    q0_ = to_array(q0);
    ik_->clamp_to_limits(q0_.data());
    base_T_ee0_ = arm::forward_kinematics(arm, q0_.data());
    feedforward_ = param<bool>("velocity_feedforward");
    JointReferenceOptions jo;
    jo.max_speed = param<double>("max_joint_speed");
    jo.integral_gain = param<double>("joint_integral_gain");
    jo.max_offset = param<double>("max_joint_offset");
    std::array<double, kMaxDof> lo{}, hi{};
    for (int i = 0; i < dof_; ++i) {
      lo[static_cast<std::size_t>(i)] = ik_->lower(i);
      hi[static_cast<std::size_t>(i)] = ik_->upper(i);
    }
    joint_ref_.emplace(dof_, lo.data(), hi.data(), jo);
    period_ = context().rate() > 0 ? 1.0 / context().rate() : 0.005;
    lo_ = lo;
    hi_ = hi;
    const control::SafetyOptions so = control::read_safety_params(
        param<bool>("guards"), [&](const char* k) { return param<double>(k); });
    std::string why;
    if (!so.is_valid(&why)) throw ConfigError(why);
    safety_ = control::SafetySupervisor(so);
    guard_blend_ = control::Blend(param<double>("guard_blend_time"));
    limits_.max_force = Eigen::Vector3d::Constant(pd_.params().max_force);
    limits_.max_force_norm = pd_.params().max_force;
    limits_.max_torque = Eigen::Vector3d::Constant(pd_.params().max_torque);
    limits_.max_torque_norm = pd_.params().max_torque;
  }

  void step(Time now) override {
    const auto st = state_.latest();
    const auto js = joints_.latest();
    const auto plan = ref_.latest();
    const bool state_ok = st && control::good_state(*st);
    const bool joints_ok = js && control::good_joints(*js, static_cast<std::size_t>(dof_));
    if (!started_) {
      if (!st || !js || static_cast<int>(js->position.size()) != dof_) return;
      if (!st->p.allFinite() || !st->v.allFinite() || !st->eta.allFinite() ||
          !st->omega.allFinite())
        return;
      // Not started from an estimator that is still initialising (flagged unreliable).
      if (st->flags & msgs::BaseState::kUnreliable) return;
      // Start from the measured arm: no jump in q_ref; hold here until a plan comes.
      std::array<double, kMaxDof> q{};
      for (int i = 0; i < dof_; ++i) {
        const auto iu = static_cast<std::size_t>(i);
        q[iu] = std::isfinite(js->position[iu]) ? js->position[iu] : q0_[iu];
      }
      joint_ref_->reset(q.data());
      q_ik_ = q;
      ik_->clamp_to_limits(q_ik_.data());
      hold_ = {st->p, st->eta.z()};
      started_ = true;
      last_ = now;
    }
    const double dt = now > last_ ? (now - last_).seconds() : period_;
    last_ = now;

    const auto [was_guard, guard, phase] = control::step_guards(
        safety_, log(), now, st.get(), state_ok, js.get(), joints_ok, plan, plan_);
    if (state_ok) last_good_ = *st;
    // Within the timeout a bad sample changes nothing: the last command stands.
    if (!guard && !state_ok && guard_blend_.weight() == 0.0) return;
    if (guard && !was_guard) {
      anchor_ = {last_good_.p, last_good_.eta.z(), last_good_.v, tau_trim_};
      frozen_ = {last_f_, last_tau_};
    }

    BaseWrench w_normal = frozen_;
    if (state_ok) w_normal = normal_law(now, *st, js.get(), joints_ok && !guard, plan_.get(), dt);
    guard_blend_.update(guard, dt);
    BaseWrench w = w_normal;
    if (guard_blend_.weight() > 0.0) {
      const control::StateUse use = control::state_use(safety_.state(), st.get());
      const msgs::BaseState& s = st && use != control::StateUse::kNone ? *st : last_good_;
      const BaseWrench ws = control::safe_wrench(pd_, use, s, anchor_, phase,
                                                 safety_.descent_time(now), safety_.options());
      w.f = guard_blend_.mix(w_normal.f, ws.f);
      w.tau = guard_blend_.mix(w_normal.tau, ws.tau);
    }
    if (phase == control::SafetyPhase::kHold) hold_seconds_ += dt;
    if (phase == control::SafetyPhase::kDescend) descend_seconds_ += dt;
    // The arm: held at its last reference (JointReference not updated) in a
    // guard or while the joint states are stale.
    std::array<double, kMaxDof> q{};
    std::copy_n(joint_ref_->command(), dof_, q.begin());
    if (control::clamp_command(w.f, w.tau, q.data(), q0_.data(), lo_.data(), hi_.data(), dof_,
                               limits_))
      ++clamped_;
    last_f_ = w.f;
    last_tau_ = w.tau;
    if (state_ok && !guard) control::update_trim(tau_trim_, w.tau, dt);
    ++steps_;
    force_sat_ += w_normal.force_saturated ? 1 : 0;
    torque_sat_ += w_normal.torque_saturated ? 1 : 0;
    auto m = cmd_.loan();
    m->stamp = now;
    m->f = w.f;
    m->tau = w.tau;
    m->q_ref.resize(static_cast<std::size_t>(dof_));  // pooled: allocates only while filling
    std::copy_n(q.begin(), dof_, m->q_ref.begin());
    m->gripper_width = std::isfinite(gripper_) ? gripper_ : 0.0;
    cmd_.publish(std::move(m));
  }

  void stop() override {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const double n = static_cast<double>(ik_solves_);
    const std::string p = name() + ".";
    set_metric(p + "ik_residual_mean", ik_solves_ ? sum_pos_res_ / n : nan);
    set_metric(p + "ik_residual_max", ik_solves_ ? max_pos_res_ : nan);
    set_metric(p + "ik_orientation_residual_mean", ik_solves_ ? sum_ori_res_ / n : nan);
    set_metric(p + "ik_failures", static_cast<double>(ik_failures_));
    set_metric(p + "hold_steps", static_cast<double>(hold_steps_));
    set_metric(p + "nonfinite_commands_dropped", static_cast<double>(nonfinite_));
    const double s = static_cast<double>(std::max<long>(steps_, 1));
    set_metric(p + "force_saturated_fraction", static_cast<double>(force_sat_) / s);
    set_metric(p + "torque_saturated_fraction", static_cast<double>(torque_sat_) / s);
    set_metric(p + "commands_clamped", static_cast<double>(clamped_));
    control::write_guard_metrics(context(), p, safety_, hold_seconds_, descend_seconds_);
  }

 private:
  /// The baseline's law on a good state: base PD to where the nominal arm
  /// reaches the plan, arm by DLS IK (updated only when `update_arm`).
  BaseWrench normal_law(Time now, const msgs::BaseState& st, const msgs::JointState* js,
                        bool update_arm, const msgs::EePlan* plan, double dt) {
    math::EeTarget tgt;
    if (plan) tgt = math::sample_plan(*plan, now);
    LevelPose base_des = hold_;
    Eigen::Vector3d v_des = Eigen::Vector3d::Zero();
    std::array<double, kMaxDof> q_goal = q0_;
    if (tgt.valid) {
      const Eigen::Matrix3d R_des = tgt.orientation.toRotationMatrix();
      base_des = base_target_for_ee(base_T_ee0_, tgt.position, R_des);
      if (feedforward_) {
        const Time h = Time::from_seconds(kFeedforwardHalfSpan);
        const auto a = math::sample_plan(*plan, Time{now.ns - h.ns});
        const auto b = math::sample_plan(*plan, Time{now.ns + h.ns});
        const auto pa =
            base_target_for_ee(base_T_ee0_, a.position, a.orientation.toRotationMatrix());
        const auto pb =
            base_target_for_ee(base_T_ee0_, b.position, b.orientation.toRotationMatrix());
        v_des = (pb.position - pa.position) / (2.0 * kFeedforwardHalfSpan);
      }
      if (update_arm) {
        const DlsIkResult r = ik_->solve(st.p, st.eta, tgt.position, R_des, q_ik_.data());
        if (r.finite) {
          q_goal = q_ik_;
          ++ik_solves_;
          sum_pos_res_ += r.position_error;
          sum_ori_res_ += r.orientation_error;
          max_pos_res_ = std::max(max_pos_res_, r.position_error);
        } else {
          // Keep the last q_ref and restart the iteration from it next time.
          ++ik_failures_;
          std::copy_n(joint_ref_->reference(), dof_, q_goal.begin());
          q_ik_ = q_goal;
        }
      }
      gripper_ = tgt.gripper_width;
    } else {
      ++hold_steps_;
    }
    // The servos sag under gravity (q settles below q_ref): JointReference
    // integrates the measured shortfall into a bounded offset.
    if (update_arm) joint_ref_->update(q_goal.data(), js->position.data(), dt);
    if (!v_des.allFinite()) v_des.setZero();
    BaseWrench w = pd_.compute(st, base_des.position, v_des, base_des.yaw);
    if (!finite(w)) {
      ++nonfinite_;
      w = {last_f_, last_tau_};  // never publish NaN: the last command again
    }
    return w;
  }

  static constexpr double kFeedforwardHalfSpan = 0.02;  // s
  Input<msgs::BaseState> state_;
  Input<msgs::JointState> joints_;
  Input<msgs::EePlan> ref_;
  Output<msgs::WholeBodyCommand> cmd_;
  BasePd pd_;
  std::optional<DlsIk> ik_;
  int dof_ = 0;
  std::array<double, kMaxDof> q0_{}, q_ik_{};
  std::optional<JointReference> joint_ref_;
  Eigen::Isometry3d base_T_ee0_ = Eigen::Isometry3d::Identity();
  double period_ = 0.005, gripper_ = 0.0;
  bool feedforward_ = true, started_ = false;
  LevelPose hold_;
  Time last_;
  long steps_ = 0, ik_solves_ = 0, ik_failures_ = 0, hold_steps_ = 0, nonfinite_ = 0;
  long force_sat_ = 0, torque_sat_ = 0;
  double sum_pos_res_ = 0, sum_ori_res_ = 0, max_pos_res_ = 0;
  // Guards.
  control::SafetySupervisor safety_;
  control::Blend guard_blend_;
  control::CommandLimits limits_;
  control::HoldAnchor anchor_;
  msgs::BaseState last_good_;
  std::shared_ptr<const msgs::EePlan> plan_;  // the last good (finite) plan
  BaseWrench frozen_;
  Eigen::Vector3d last_f_ = Eigen::Vector3d::Zero(), last_tau_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d tau_trim_ = Eigen::Vector3d::Zero();
  std::array<double, kMaxDof> lo_{}, hi_{};
  double hold_seconds_ = 0, descend_seconds_ = 0;
  long clamped_ = 0;
};

/// Holds a level base pose with the arm at q0.
class BaseHold final : public PdNode {
 public:
  static void describe(NodeSpec& s) {
    s.doc(
         "Holds the base at a level pose (target position, yaw) with a saturated position and "
         "attitude PD, the arm at its nominal posture q0.")
        .default_rate(200.0)
        .input<msgs::BaseState>("state", "base state (p, v world; eta ZYX; omega body)")
        .input<msgs::JointState>("joints", "arm joint encoders (unused; for port compatibility)",
                                 InputOptions{.required = false})
        .input<msgs::BaseState>("reference",
                                "optional moving target: p, v (world) and yaw = eta.z; once one "
                                "arrives it replaces target/yaw (e.g. trajectory_generator)",
                                InputOptions{.required = false})
        .output<msgs::WholeBodyCommand>("command", "u = [f (world), tau (body), q_ref = q0]");
    s.param("target", std::vector<double>{0.1, 0.0, 1.45},
            "base position to hold, world (default: sim_mujoco's start without randomize)")
        .unit("m")
        .size(3);
    s.param("yaw", 0.0, "yaw to hold").unit("rad").range(-M_PI, M_PI);
    s.param("hold_initial_pose", false,
            "hold the first measured position and yaw instead of target/yaw");
    s.param("gripper_width", 0.02, "commanded gripper opening").unit("m").range(0.0, 0.2);
    describe_base_pd(s);
  }

  void configure() override {
    state_ = input<msgs::BaseState>("state");
    ref_ = input<msgs::BaseState>("reference");
    cmd_ = output<msgs::WholeBodyCommand>("command");
    pd_ = BasePd(read_base_pd());
    const auto t = param<std::vector<double>>("target");
    target_ = {Eigen::Vector3d(t[0], t[1], t[2]), param<double>("yaw")};
    from_first_ = param<bool>("hold_initial_pose");
    q0_ = param<std::vector<double>>("q0");
    gripper_ = param<double>("gripper_width");
  }

  void step(Time now) override {
    const auto st = state_.latest();
    if (!st) return;
    if (from_first_ && !latched_) {
      target_ = {st->p, st->eta.z()};
      latched_ = true;
    }
    Eigen::Vector3d v_des = Eigen::Vector3d::Zero();
    if (const auto r = ref_.latest();
        r && r->p.allFinite() && r->v.allFinite() && r->eta.allFinite()) {
      target_ = {r->p, r->eta.z()};
      v_des = r->v;
    }
    const BaseWrench w = pd_.compute(*st, target_.position, v_des, target_.yaw);
    if (!finite(w)) return;
    last_error_ = (st->p - target_.position).norm();
    max_error_ = std::max(max_error_, last_error_);
    auto m = cmd_.loan();
    m->stamp = now;
    m->f = w.f;
    m->tau = w.tau;
    m->q_ref.assign(q0_.begin(), q0_.end());  // pooled: allocates only while filling
    m->gripper_width = gripper_;
    cmd_.publish(std::move(m));
  }

  void stop() override {
    set_metric(name() + ".max_position_error", max_error_);
    set_metric(name() + ".final_position_error", last_error_);
  }

 private:
  Input<msgs::BaseState> state_, ref_;
  Output<msgs::WholeBodyCommand> cmd_;
  BasePd pd_;
  LevelPose target_;
  bool from_first_ = false, latched_ = false;
  std::vector<double> q0_;
  double gripper_ = 0.02, max_error_ = 0.0, last_error_ = 0.0;
};

}  // namespace amflow::ik

AMFLOW_PLUGIN(controller_ik, "0.1.0", amflow::node_type<amflow::ik::IkController>("ik_controller"),
              amflow::node_type<amflow::ik::BaseHold>("base_hold"));
