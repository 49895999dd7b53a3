// The eval_odometry plugin: a waypoint base reference to fly estimators
// around (trajectory_generator) and their accuracy against ground truth
// (trajectory_metrics, into metrics.json).
#include <array>
#include <cmath>
#include <optional>
#include <stdexcept>

#include "amflow/math/rotation.hpp"
#include "amflow/msgs/all.hpp"
#include "amflow/plugin.hpp"
#include "odometry_metrics.hpp"
#include "waypoint_trajectory.hpp"

namespace amflow::eval {

class TrajectoryGenerator final : public Node {
 public:
  static void describe(NodeSpec& s) {
    s.doc(
         "Base reference through waypoints (x, y, z, yaw): minimum-jerk legs that stop at each "
         "waypoint, as fast as max_speed and max_yaw_rate allow. Publishes p, v (world), eta = "
         "(0, 0, yaw) and omega = (0, 0, yaw rate) as a BaseState (feed base_hold.reference).")
        .default_rate(100.0)
        .output<msgs::BaseState>("reference", "desired level base state");
    s.param("waypoints", std::vector<double>{0.1, 0.0, 1.45, 0.0, 1.1, 0.0, 1.45, 0.0},
            "x, y, z (m), yaw (rad) per waypoint, flattened; the first is the start pose");
    s.param("max_speed", 2.0, "peak speed of a leg").unit("m/s").range(0.01, 20);
    s.param("max_yaw_rate", 0.5, "peak yaw rate of a leg").unit("rad/s").range(0.01, 10);
    s.param("start_time", 2.0, "hold the first waypoint until then").unit("s").range(0, 1e4);
    s.param("dwell", 0.0, "pause at each waypoint").unit("s").range(0, 1e4);
  }
  void configure() override {
    out_ = output<msgs::BaseState>("reference");
    try {
      traj_.emplace(param<std::vector<double>>("waypoints"), param<double>("max_speed"),
                    param<double>("max_yaw_rate"), param<double>("start_time"),
                    param<double>("dwell"));
    } catch (const std::invalid_argument& e) {
      throw ConfigError("waypoints", e.what());
    }
  }
  void start() override {
    set_metric(name() + ".path_length", traj_->length());
    set_metric(name() + ".end_time", traj_->end_time());
  }
  void step(Time now) override {
    const TrajectorySample r = traj_->sample(now.seconds());
    auto m = out_.loan();
    m->stamp = now;
    m->p = r.p;
    m->v = r.v;
    m->eta = {0.0, 0.0, r.yaw};
    m->omega = {0.0, 0.0, r.yaw_rate};
    m->flags = 0;
    out_.publish(std::move(m));
  }

 private:
  Output<msgs::BaseState> out_;
  std::optional<WaypointTrajectory> traj_;
};

class TrajectoryMetrics final : public Node {
 public:
  static void describe(NodeSpec& s) {
    s.doc(
         "Accuracy of an estimated base state against ground truth, same world frame, no "
         "alignment (samples paired by stamp): ATE RMSE, RPE per rpe_distance, final drift in % "
         "of the distance flown, max roll/pitch and yaw error, 1 s relative error while "
         "hovering, flagged sample counts; written to metrics.json at the end.")
        .default_rate(200.0)
        .input<msgs::BaseState>("estimate", "estimated base state", InputOptions{.queue = 64})
        .input<msgs::BaseState>("ground_truth", "true base state", InputOptions{.queue = 64})
        .output<msgs::Scalar>("position_error", "|p_est - p_gt| of the latest pair, m",
                              {.unit = "m"});
    s.param("start_time", 1.0, "samples before this are ignored").unit("s").range(0, 1e4);
    s.param("rpe_distance", 10.0, "distance of the relative pose error").unit("m").range(0.1, 1e4);
    s.param("hover_speed", 0.1, "below this true speed the vehicle counts as hovering")
        .unit("m/s")
        .range(0.0, 10);
  }
  void configure() override {
    est_ = input<msgs::BaseState>("estimate");
    gt_ = input<msgs::BaseState>("ground_truth");
    err_ = output<msgs::Scalar>("position_error");
    start_ = Time::from_seconds(param<double>("start_time"));
    rpe_ = param<double>("rpe_distance");
    hover_ = param<double>("hover_speed");
    samples_.reserve(200 * 600);
  }
  void step(Time now) override {
    while (auto g = gt_.pop()) {
      if (gt_count_ == gt_ring_.size()) gt_head_ = (gt_head_ + 1) % gt_ring_.size(), --gt_count_;
      gt_ring_[(gt_head_ + gt_count_++) % gt_ring_.size()] = *g;
    }
    while (auto e = est_.pop()) {
      if (e->stamp < start_) continue;
      for (std::size_t i = 0; i < gt_count_; ++i) {
        const msgs::BaseState& g = gt_ring_[(gt_head_ + i) % gt_ring_.size()];
        if (std::llabs(g.stamp.ns - e->stamp.ns) > 1000) continue;
        samples_.push_back({e->stamp.seconds(), e->p, g.p, e->eta, g.eta, g.v, e->flags});
        auto m = err_.loan();
        m->stamp = now;
        m->value = (e->p - g.p).norm();
        err_.publish(std::move(m));
        break;
      }
    }
  }
  void stop() override {
    const OdometryReport r = evaluate_odometry(samples_, rpe_, hover_);
    constexpr double kDeg = 180.0 / M_PI;
    set_metric("odometry_samples", static_cast<double>(r.samples));
    set_metric("ate_rmse_m", r.ate_rmse);
    set_metric("ate_max_m", r.ate_max);
    set_metric("distance_m", r.distance);
    set_metric("final_error_m", r.final_error);
    set_metric("final_drift_percent", r.final_drift_percent);
    set_metric("rpe_mean_m", r.rpe_mean);
    set_metric("rpe_max_m", r.rpe_max);
    set_metric("max_roll_pitch_error_deg", r.max_roll_pitch_error * kDeg);
    set_metric("max_yaw_error_deg", r.max_yaw_error * kDeg);
    set_metric("hover_1s_error_rms_m", r.hover_1s_rms);
    set_metric("hover_1s_error_max_m", r.hover_1s_max);
    set_metric("hover_windows", static_cast<double>(r.hover_windows));
    set_metric("degenerate_samples", static_cast<double>(r.degenerate_samples));
    set_metric("unreliable_samples", static_cast<double>(r.unreliable_samples));
  }

 private:
  Input<msgs::BaseState> est_, gt_;
  Output<msgs::Scalar> err_;
  Time start_;
  double rpe_ = 10.0, hover_ = 0.1;
  std::array<msgs::BaseState, 128> gt_ring_{};
  std::size_t gt_head_ = 0, gt_count_ = 0;
  std::vector<OdometrySample> samples_;
};

}  // namespace amflow::eval

AMFLOW_PLUGIN(eval_odometry, "0.1.0",
              amflow::node_type<amflow::eval::TrajectoryGenerator>("trajectory_generator"),
              amflow::node_type<amflow::eval::TrajectoryMetrics>("trajectory_metrics"));
