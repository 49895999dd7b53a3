// The task_peg plugin: the peg-in-hole task's scripted reference source and
// its evaluation node. Both only use messages: they work with the simulator
// or with real hardware that provides the same ports.
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "amflow/arm/arm_description.hpp"
#include "amflow/math/plan_sampling.hpp"
#include "amflow/math/rotation.hpp"
#include "amflow/msgs/all.hpp"
#include "amflow/plugin.hpp"
#include "amflow/task/metrics.hpp"
#include "human_demo.hpp"
#include "scripted_insertion.hpp"

namespace amflow::task {

namespace {
/// An EePlan chunk of `horizon` waypoints dt apart from `now`, sampled from a
/// path with at(t_seconds) -> Isometry3d (the scripted and the human paths).
template <class Path>
void sample_chunk(const Path& path, Time now, int horizon, Time dt, double width,
                  msgs::EePlan& plan) {
  plan.stamp = now;
  plan.waypoints.resize(static_cast<std::size_t>(horizon));
  for (int k = 0; k < horizon; ++k) {
    auto& w = plan.waypoints[static_cast<std::size_t>(k)];
    w.t = Time{now.ns + k * dt.ns};
    const Eigen::Isometry3d T = path.at(w.t.seconds());
    w.position = T.translation();
    w.orientation = Eigen::Quaterniond(T.linear());
    w.gripper_width = width;
  }
}
}  // namespace

/// Publishes EePlan chunks along the scripted approach-and-insert path.
class ScriptedInsertion final : public Node {
 public:
  static void describe(NodeSpec& s) {
    s.doc(
         "Scripted approach-and-insert reference for peg-in-hole: from the EE pose at start, a "
         "min-jerk approach to a pre-insert pose aligned with the true hole, a hold, then a "
         "constant-speed insertion. Publishes EePlan chunks like a policy does (stamped now, "
         "`horizon` waypoints `dt` apart).")
        .default_rate(10.0)
        .input<msgs::TaskStatus>("task", "true hole frame and tool tip (from the simulator)")
        .input<msgs::Pose>("ee_pose", "measured world_T_ee (start pose and tool offset)")
        .output<msgs::EePlan>("ee_plan", "EE reference chunk");
    s.param("standoff", 0.12, "tool tip distance in front of the hole face before inserting")
        .unit("m")
        .range(0.0, 1.0);
    s.param("depth", 0.05, "final tool-tip depth past the hole face").unit("m").range(0.0, 0.5);
    s.param("approach_speed", 0.15, "mean approach speed").unit("m/s").range(0.01, 2.0);
    s.param("insert_speed", 0.03, "insertion speed").unit("m/s").range(0.001, 0.5);
    s.param("min_approach_time", 2.0, "shortest approach").unit("s").range(0.1, 60);
    s.param("hold_time", 1.0, "pause at the pre-insert pose").unit("s").range(0.0, 60);
    s.param("start_delay", 0.5, "wait before moving").unit("s").range(0.0, 60);
    s.param("horizon", 16, "waypoints per chunk").range(1, 256);
    s.param("dt", 0.1, "time between waypoints").unit("s").range(0.001, 1.0);
    s.param("gripper_width", 0.02, "gripper width of every waypoint (closed on the stick)")
        .unit("m")
        .range(0.0, 0.2);
  }

  void configure() override {
    task_ = input<msgs::TaskStatus>("task");
    ee_ = input<msgs::Pose>("ee_pose");
    out_ = output<msgs::EePlan>("ee_plan");
    p_.standoff = param<double>("standoff");
    p_.depth = param<double>("depth");
    p_.approach_speed = param<double>("approach_speed");
    p_.insert_speed = param<double>("insert_speed");
    p_.min_approach_time = param<double>("min_approach_time");
    p_.hold_time = param<double>("hold_time");
    p_.start_delay = param<double>("start_delay");
    horizon_ = param<int>("horizon");
    dt_ = Time::from_seconds(param<double>("dt"));
    width_ = param<double>("gripper_width");
  }

  void step(Time now) override {
    if (!path_) {
      const auto task = task_.latest();
      const auto ee = ee_.latest();
      if (!task || !ee) return;  // wait for the first ground truth
      const Eigen::Isometry3d T_ee = math::to_isometry(ee->position, ee->orientation);
      // The tool offset is measured, not typed in: tip in the EE frame.
      const Eigen::Vector3d tool = T_ee.inverse() * task->tool_tip;
      path_.emplace(p_, now.seconds(), T_ee, tool,
                    math::to_isometry(task->target_position, task->target_orientation));
      log().info("scripted insertion: pre-insert at ",
                 path_->pre_insert().translation().transpose(), ", ends at t = ", path_->end_time(),
                 " s");
    }
    auto plan = out_.loan();
    sample_chunk(*path_, now, horizon_, dt_, width_, *plan);
    out_.publish(std::move(plan));
  }

 private:
  Input<msgs::TaskStatus> task_;
  Input<msgs::Pose> ee_;
  Output<msgs::EePlan> out_;
  InsertionPathParams p_;
  std::optional<InsertionPath> path_;
  int horizon_ = 16;
  Time dt_;
  double width_ = 0.02;
};

/// A human-like demonstrator for the handheld UMI device (see human_demo.hpp).
class HumanDemonstrator final : public Node {
 public:
  static void describe(NodeSpec& s) {
    s.doc(
         "Scripted human-like peg-in-hole demonstrator for the handheld UMI device: a reaction "
         "delay, a bowed minimum-jerk reach to a pre-insert pose aimed by eye (slightly off), a "
         "visual correction onto the hole axis, a hold, a minimum-jerk push, and hand tremor; "
         "every choice drawn from the node's seeded generator. Publishes dense EePlan chunks "
         "(`horizon` waypoints `dt` apart) for the hand to follow.")
        .default_rate(50.0)
        .input<msgs::TaskStatus>("task", "true hole frame and tool tip (what the person sees)")
        .input<msgs::Pose>("ee_pose", "measured world_T_ee (start pose and tool offset)")
        .output<msgs::EePlan>("ee_plan", "where the hand moves the device")
        .output<msgs::EePlan>("intended_plan",
                              "where the person means the device to be: ee_plan without the "
                              "wobble (record this as the demonstration's action)");
    s.param("horizon", 10, "waypoints per chunk").range(1, 256);
    s.param("dt", 0.02, "time between waypoints").unit("s").range(0.001, 1.0);
    s.param("gripper_width", 0.02, "gripper width of every waypoint (closed on the stick)")
        .unit("m")
        .range(0.0, 0.2);
    s.param("tremor", 0.0015, "hand tremor amplitude per axis").unit("m").range(0.0, 0.02);
    s.param("reach_speed_max", 0.22, "fastest mean reach speed").unit("m/s").range(0.05, 2.0);
    s.param("wobble", 0.0,
            "amplitude per axis of the hand's unintended slow wander (0.2-0.8 Hz) while reaching, "
            "fading out over the visual correction; intended_plan leaves it out, so a recorder "
            "fed by it learns to bring the device back (DART-style corrective labels)")
        .unit("m")
        .range(0.0, 0.05);
    s.param("wobble_angle", 0.0, "the wobble's angular amplitude per axis")
        .unit("rad")
        .range(0.0, 0.2);
  }

  void configure() override {
    task_ = input<msgs::TaskStatus>("task");
    ee_ = input<msgs::Pose>("ee_pose");
    out_ = output<msgs::EePlan>("ee_plan");
    intended_ = output<msgs::EePlan>("intended_plan");
    horizon_ = param<int>("horizon");
    dt_ = Time::from_seconds(param<double>("dt"));
    width_ = param<double>("gripper_width");
    p_.tremor = param<double>("tremor");
    p_.wobble = param<double>("wobble");
    p_.wobble_angle = param<double>("wobble_angle");
    p_.speed_max = param<double>("reach_speed_max");
    p_.speed_min = std::min(p_.speed_min, p_.speed_max);
  }

  void step(Time now) override {
    if (!demo_) {
      const auto task = task_.latest();
      const auto ee = ee_.latest();
      if (!task || !ee) return;
      const Eigen::Isometry3d T_ee = math::to_isometry(ee->position, ee->orientation);
      const Eigen::Vector3d tool = T_ee.inverse() * task->tool_tip;
      demo_.emplace(p_, rng(), now.seconds(), T_ee, tool,
                    math::to_isometry(task->target_position, task->target_orientation));
      log().info("human demonstrator: aims at ", demo_->aimed_pose().translation().transpose(),
                 ", push ends at t = ", demo_->end_time(), " s");
    }
    auto plan = out_.loan();
    sample_chunk(*demo_, now, horizon_, dt_, width_, *plan);
    out_.publish(std::move(plan));
    if (intended_.connected()) {
      struct Intended {
        const HumanDemonstration& d;
        Eigen::Isometry3d at(double t) const { return d.intended(t); }
      };
      auto meant = intended_.loan();
      sample_chunk(Intended{*demo_}, now, horizon_, dt_, width_, *meant);
      intended_.publish(std::move(meant));
    }
  }

 private:
  Input<msgs::TaskStatus> task_;
  Input<msgs::Pose> ee_;
  Output<msgs::EePlan> out_, intended_;
  HumanDemoParams p_;
  std::optional<HumanDemonstration> demo_;
  int horizon_ = 10;
  Time dt_;
  double width_ = 0.02;
};

/// The paper's metrics for any pipeline: success, insertion time, rho_ee and
/// U_tilt, written to metrics.json.
class TaskMetricsNode final : public Node {
 public:
  static void describe(NodeSpec& s) {
    s.doc(
         "Peg-in-hole evaluation: success (inserted before the time limit), insertion_time, the "
         "paper's normalised EE error norm_ee_error = mean |p_ee - p_ee_des| / L_arm and maximum "
         "base tilt max_tilt_deg = max sqrt(roll^2 + pitch^2). Also publishes the reference it "
         "compares against (for recording and plots).")
        .default_rate(100.0)
        .input<msgs::Pose>("ee_pose", "measured (true) world_T_ee")
        .input<msgs::EePlan>("ee_reference", "the EE plan being followed")
        .input<msgs::BaseState>("base_state", "true base state (tilt)")
        .input<msgs::TaskStatus>("task", "true task state (success)",
                                 InputOptions{.required = false})
        .output<msgs::Pose>("ee_target", "the plan sampled at this node's rate");
    s.param("arm_length", arm::default_arm().reach(),
            "L_arm normalising the EE error (default: the shared arm description's reach)")
        .unit("m")
        .min(1e-3);
    s.param("start_time", 0.0, "ignore samples before this time").unit("s").min(0.0);
    s.param("time_limit", 1e9, "a success after this time does not count").unit("s").min(0.0);
    s.param("prefix", "", "prefix of the metric names (two instances in one pipeline)");
    s.param("end_after_success", -1.0,
            "end the run this long after the insertion (the trial is over, as in the paper's "
            "experiments); negative: run the pipeline's full duration")
        .unit("s")
        .min(-1.0);
    s.param("flip_tilt", 30.0,
            "a base tilt sqrt(roll^2 + pitch^2) above this, at any time after start_time, is a "
            "flip (metric `flipped`; the tilt is taken whether or not a reference exists)")
        .unit("deg")
        .range(1.0, 180.0);
  }

  void configure() override {
    flip_tilt_ = param<double>("flip_tilt") * M_PI / 180.0;
    ee_ = input<msgs::Pose>("ee_pose");
    ref_ = input<msgs::EePlan>("ee_reference");
    base_ = input<msgs::BaseState>("base_state");
    task_ = input<msgs::TaskStatus>("task");
    target_ = output<msgs::Pose>("ee_target");
    metrics_.emplace(param<double>("arm_length"));
    start_ = Time::from_seconds(param<double>("start_time"));
    limit_ = Time::from_seconds(param<double>("time_limit"));
    prefix_ = param<std::string>("prefix");
    end_after_ = param<double>("end_after_success");
  }

  void step(Time now) override {
    if (const auto t = task_.latest(); t && t->success && !inserted_at_ && now <= limit_)
      inserted_at_ = t->stamp;
    if (inserted_at_ && end_after_ >= 0.0 && !ended_ &&
        now >= *inserted_at_ + Time::from_seconds(end_after_)) {
      ended_ = true;
      end_run("inserted at t = " + std::to_string(inserted_at_->seconds()) + " s");
    }
    const auto ee = ee_.latest();
    const auto ref = ref_.latest();
    const auto base = base_.latest();
    if (base && now >= start_) {
      const double tilt = task::tilt_from_euler(base->eta);
      if (std::isfinite(tilt)) max_tilt_any_ = std::max(max_tilt_any_, tilt);
    }
    if (!ee || !ref || !base || now < start_) return;
    const math::EeTarget target = math::sample_plan(*ref, now);
    if (!target.valid) return;
    metrics_->add(ee->position, target.position, base->eta);
    sum_err_ += (ee->position - target.position).norm();
    auto m = target_.loan();
    m->stamp = now;
    m->position = target.position;
    m->orientation = target.orientation;
    target_.publish(std::move(m));
  }

  void stop() override {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const auto n = metrics_->samples();
    set_metric(prefix_ + "success", inserted_at_ ? 1.0 : 0.0);
    set_metric(prefix_ + "insertion_time", inserted_at_ ? inserted_at_->seconds() : nan);
    set_metric(prefix_ + "norm_ee_error", n ? metrics_->rho_ee() : nan);
    set_metric(prefix_ + "mean_ee_error_m", n ? sum_err_ / static_cast<double>(n) : nan);
    set_metric(prefix_ + "max_tilt_deg", n ? metrics_->u_tilt_deg() : nan);
    set_metric(prefix_ + "flipped", max_tilt_any_ > flip_tilt_ ? 1.0 : 0.0);
  }

 private:
  double flip_tilt_ = 0.0, max_tilt_any_ = 0.0;  // rad
  Input<msgs::Pose> ee_;
  Input<msgs::EePlan> ref_;
  Input<msgs::BaseState> base_;
  Input<msgs::TaskStatus> task_;
  Output<msgs::Pose> target_;
  std::optional<TaskMetrics> metrics_;
  std::optional<Time> inserted_at_;
  Time start_, limit_;
  std::string prefix_;
  double sum_err_ = 0.0, end_after_ = -1.0;
  bool ended_ = false;
};

/// The EE pose as the aerial platform knows it: whole-body FK of the
/// estimated base state and the joint encoders. What a policy sees on the
/// drone in place of the handheld device's tracked pose.
class EeForwardKinematics final : public Node {
 public:
  static void describe(NodeSpec& s) {
    s.doc(
         "Estimated world_T_ee from the base state estimate (mocap or LIO) and the arm's joint "
         "encoders, by the shared arm description's whole-body FK. Publishes nothing until both "
         "inputs have arrived, and nothing for a non-finite state or joint vector of the wrong "
         "size (counted in the metric `<node>.skipped`).")
        .default_rate(100.0)
        .input<msgs::BaseState>("state", "estimated base state (world frame)")
        .input<msgs::JointState>("joints", "arm joint encoders")
        .output<msgs::Pose>("ee_pose", "estimated world_T_ee, stamped with the state");
  }

  void configure() override {
    state_ = input<msgs::BaseState>("state");
    joints_ = input<msgs::JointState>("joints");
    out_ = output<msgs::Pose>("ee_pose");
  }

  void step(Time /*now*/) override {
    const auto x = state_.latest();
    const auto q = joints_.latest();
    if (!x || !q) return;
    const auto& arm = arm::default_arm();
    const bool ok = x->p.allFinite() && x->eta.allFinite() &&
                    q->position.size() == static_cast<std::size_t>(arm.dof()) &&
                    std::all_of(q->position.begin(), q->position.end(),
                                [](double v) { return std::isfinite(v); });
    if (!ok) {
      ++skipped_;
      return;
    }
    const Eigen::Isometry3d T = arm::whole_body_fk(arm, x->p, x->eta, q->position.data());
    auto m = out_.loan();
    m->stamp = x->stamp;
    m->position = T.translation();
    m->orientation = Eigen::Quaterniond(T.linear());
    out_.publish(std::move(m));
  }

  void stop() override { set_metric(name() + ".skipped", static_cast<double>(skipped_)); }

 private:
  Input<msgs::BaseState> state_;
  Input<msgs::JointState> joints_;
  Output<msgs::Pose> out_;
  std::uint64_t skipped_ = 0;
};

}  // namespace amflow::task

AMFLOW_PLUGIN(task_peg, "0.1.0",
              amflow::node_type<amflow::task::ScriptedInsertion>("scripted_insertion"),
              amflow::node_type<amflow::task::HumanDemonstrator>("human_demonstrator"),
              amflow::node_type<amflow::task::TaskMetricsNode>("task_metrics"),
              amflow::node_type<amflow::task::EeForwardKinematics>("ee_forward_kinematics"));
