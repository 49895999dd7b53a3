// The estimator_lio plugin: LiDAR-inertial odometry (FAST-LIO2-class) into
// the BaseState the controllers use, so that outdoor pipelines swap the
// mocap estimator for this one node. The algorithm lives in amflow_lio.
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>

#include "amflow/lio/lio_filter.hpp"
#include "amflow/math/rotation.hpp"
#include "amflow/msgs/all.hpp"
#include "amflow/plugin.hpp"

namespace amflow::lio {

class LioEstimator final : public Node {
 public:
  static void describe(NodeSpec& s) {
    s.doc(
         "LiDAR-inertial odometry (FAST-LIO2-class): IMU propagation on the manifold, per-point "
         "motion undistortion, hashed-voxel local map with LRU eviction, point-to-plane iterated "
         "error-state Kalman filter. Publishes the base state at the IMU rate (trigger it on "
         "`imu`) in the world frame fixed by the initial pose (initial_position / initial_yaw or "
         "the first `initial_pose` message) and gravity; flags kUnreliable before initialisation, "
         "after IMU gaps, when scans stop matching or stop arriving (lidar_timeout) and when "
         "the IMU stops (imu_timeout), kDegenerate when the scan constrains some "
         "pose direction poorly.")
        .input<msgs::Imu>("imu", "IMU samples, body (= base) frame", InputOptions{.queue = 64})
        .input<msgs::PointCloud>("lidar", "scans, LiDAR frame, per-point time offsets",
                                 InputOptions{.feedthrough = false, .queue = 4})
        .input<msgs::Pose>("initial_pose",
                           "optional world_T_base at the start (GNSS/compass, a surveyed pad): "
                           "its position and yaw replace initial_position/initial_yaw",
                           InputOptions{.required = false, .feedthrough = false, .queue = 1})
        .output<msgs::BaseState>("state", "p, v (world), eta (ZYX), omega (body), flags")
        .output<msgs::Scalar>("matched_points", "points with a valid plane in the last update",
                              {.unit = "1"})
        .output<msgs::Scalar>("degeneracy", "smallest pose-information eigenvalue of the update")
        .output<msgs::Scalar>("iterations", "IEKF iterations of the last update", {.unit = "1"})
        .output<msgs::Scalar>("solve_time", "wall time of the scan processing, s", {.unit = "s"})
        .output<msgs::PointCloud>("map",
                                  "the local map's points in the world frame (the state's), "
                                  "every map_period; only computed when connected (a "
                                  "pcd_writer of the pcl_io plugin saves it)");
    const LioOptions d;
    s.param("initial_position", std::vector<double>{0.1, 0.0, 1.45},
            "base (IMU) position in world at start (default: sim_mujoco's start without "
            "randomize)")
        .unit("m")
        .size(3);
    s.param("initial_yaw", 0.0, "base yaw in world at start").unit("rad").range(-M_PI, M_PI);
    s.param("lidar_translation", std::vector<double>{0.0, 0.0, -0.12},
            "LiDAR origin in the base/IMU frame (sim_mujoco: site `lidar` at (0, 0, -0.12))")
        .unit("m")
        .size(3);
    s.param("lidar_rpy", std::vector<double>{M_PI, 0.0, 0.0},
            "imu_R_lidar as ZYX (roll, pitch, yaw) (sim_mujoco: mounted upside down, quat "
            "(0 1 0 0) = 180 deg about x)")
        .unit("rad")
        .size(3);
    s.param("estimate_extrinsic", false, "estimate the LiDAR-IMU extrinsic online");
    s.param("lidar_time_offset", 0.0, "added to LiDAR stamps to get IMU time")
        .unit("s")
        .range(-1, 1);
    s.param("gyro_noise", d.noise.gyro_noise, "gyro noise density")
        .unit("rad/s/sqrt(Hz)")
        .range(1e-7, 1);
    s.param("accel_noise", d.noise.accel_noise, "accelerometer noise density")
        .unit("m/s^2/sqrt(Hz)")
        .range(1e-6, 10);
    s.param("gyro_bias_walk", d.noise.gyro_bias_walk, "gyro bias random walk")
        .unit("rad/s^2/sqrt(Hz)")
        .range(0, 1);
    s.param("accel_bias_walk", d.noise.accel_bias_walk, "accelerometer bias random walk")
        .unit("m/s^3/sqrt(Hz)")
        .range(0, 10);
    s.param("gravity", d.gravity, "gravity magnitude").unit("m/s^2").range(9.0, 10.5);
    s.param("align_gravity", d.align_gravity,
            "rotate the output about the initial position so the estimated gravity is -z");
    s.param("init_accel_bias_std", d.init_accel_bias_std,
            "accelerometer bias std at start (the turn-on bias); also the prior of the "
            "gravity direction, which a horizontal bias looks like at rest")
        .unit("m/s^2")
        .range(1e-5, 1.0);
    s.param("init_samples", d.init.samples, "IMU samples at rest for the initialisation")
        .range(1, 10000);
    s.param("scan_leaf", d.scan_leaf, "downsampling voxel of each scan").unit("m").range(0.01, 5);
    s.param("blind", d.blind, "returns closer than this are dropped").unit("m").range(0, 10);
    s.param("max_range", d.max_range, "returns farther than this are dropped")
        .unit("m")
        .range(1, 1000);
    s.param("map_voxel", d.map.voxel_size, "map voxel edge").unit("m").range(0.05, 10);
    s.param("map_capacity", static_cast<int>(d.map.capacity), "map voxels kept (LRU eviction)")
        .range(100, 10000000);
    s.param("map_points_per_voxel", d.map.max_points_per_voxel, "points kept per voxel")
        .range(1, 100);
    s.param("map_min_point_distance", d.map.min_point_distance,
            "a point this close to one in its voxel is not added")
        .unit("m")
        .range(0, 10);
    s.param("num_neighbours", d.match.num_neighbours, "k of the k-NN plane fit")
        .range(3, kMaxNeighbours);
    s.param("plane_threshold", d.match.plane_threshold,
            "neighbours must lie this close to the plane")
        .unit("m")
        .range(1e-3, 1);
    s.param("max_residual", d.match.max_residual, "point-to-plane outlier gate")
        .unit("m")
        .range(1e-3, 10);
    s.param("point_noise", d.match.point_noise, "std of one point-to-plane residual on an exact plane")
        .unit("m")
        .range(1e-4, 1);
    s.param("plane_fit_noise", d.match.plane_fit_noise,
            "a residual's variance is point_noise^2 + this x its plane fit's mean squared "
            "distance (curved patches count less); 0: all equal")
        .range(0, 1000);
    s.param("max_iterations", d.match.max_iterations, "IEKF iterations per scan").range(1, 50);
    s.param("min_matched_points", d.match.min_matched_points,
            "fewer matched points: the scan is not used and the state is flagged unreliable")
        .range(6, 100000);
    s.param("degeneracy_threshold", d.match.degeneracy_threshold,
            "smallest pose-information eigenvalue below which the state is flagged degenerate")
        .range(0, 1e6);
    s.param("max_imu_gap", d.max_imu_gap, "longer IMU gaps are flagged").unit("s").range(1e-3, 10);
    s.param("gap_rate_std", d.gap_rate_std,
            "across an IMU gap longer than max_imu_gap the attitude's std grows by this x the "
            "gap (what the vehicle could have turned meanwhile)")
        .unit("rad/s")
        .range(0, 100);
    s.param("gap_accel_std", d.gap_accel_std,
            "the same for velocity (x gap) and position (x gap^2 / 2)")
        .unit("m/s^2")
        .range(0, 1000);
    s.param("gap_settle_time", d.gap_settle_time,
            "after an IMU gap, scans ending within this time correct the state but are kept out "
            "of the map, and the state is flagged kUnreliable")
        .unit("s")
        .range(0, 100);
    s.param("imu_gate", d.imu_gate.enabled,
            "hold single-sample IMU shocks (a jump beyond imu_max_gyro_jump or "
            "imu_max_accel_jump from the last accepted sample) instead of integrating them; "
            "a jump that lasts over 3 samples is believed");
    s.param("imu_max_gyro_jump", d.imu_gate.max_gyro_jump,
            "largest believable change of the angular velocity between two samples")
        .unit("rad/s")
        .range(1e-3, 1e4);
    s.param("imu_max_accel_jump", d.imu_gate.max_accel_jump,
            "largest believable change of the specific force between two samples")
        .unit("m/s^2")
        .range(1e-3, 1e5);
    s.param("scan_timeout", d.scan_timeout, "no good update for this long: unreliable")
        .unit("s")
        .range(0.01, 100);
    s.param("lidar_timeout", 0.5,
            "watchdog: no LiDAR scan *arrived* for this long (sim/wall time of the node's steps, "
            "from the initialisation on): the state is flagged kUnreliable (IMU-only propagation: "
            "position and yaw unobserved, drifting as t^2)")
        .unit("s")
        .range(0.01, 100);
    s.param("map_period", 1.0,
            "the `map` output is published this often (node time), from the initialisation on")
        .unit("s")
        .range(0.01, 3600);
    s.param("imu_timeout", 0.05,
            "watchdog: no IMU sample arrived for this long: the last state is published again, "
            "with its old stamp, flagged kUnreliable (needs the node stepped by a rate, not "
            "triggered on imu: triggered, no IMU means no step and no state at all)")
        .unit("s")
        .range(1e-3, 100);
  }

  void configure() override {
    imu_ = input<msgs::Imu>("imu");
    lidar_ = input<msgs::PointCloud>("lidar");
    pose_ = input<msgs::Pose>("initial_pose");
    state_ = output<msgs::BaseState>("state");
    matched_ = output<msgs::Scalar>("matched_points");
    degeneracy_ = output<msgs::Scalar>("degeneracy");
    iterations_ = output<msgs::Scalar>("iterations");
    solve_time_ = output<msgs::Scalar>("solve_time");
    map_out_ = output<msgs::PointCloud>("map");
    map_period_ = Time::from_seconds(param<double>("map_period"));
    LioOptions o;
    auto vec3 = [&](const char* key) {
      const auto v = param<std::vector<double>>(key);
      const Eigen::Vector3d x(v[0], v[1], v[2]);
      if (!x.allFinite()) throw ConfigError(key, std::string(key) + ": every entry must be finite");
      return x;
    };
    o.initial_position = vec3("initial_position");
    o.initial_yaw = param<double>("initial_yaw");
    o.t_IL = vec3("lidar_translation");
    o.R_IL = math::euler_zyx_to_rotation(vec3("lidar_rpy"));
    o.match.estimate_extrinsic = param<bool>("estimate_extrinsic");
    o.noise.estimate_extrinsic = o.match.estimate_extrinsic;
    o.lidar_time_offset = param<double>("lidar_time_offset");
    o.noise.gyro_noise = param<double>("gyro_noise");
    o.noise.accel_noise = param<double>("accel_noise");
    o.noise.gyro_bias_walk = param<double>("gyro_bias_walk");
    o.noise.accel_bias_walk = param<double>("accel_bias_walk");
    o.gravity = param<double>("gravity");
    o.align_gravity = param<bool>("align_gravity");
    o.init.samples = param<int>("init_samples");
    o.init_accel_bias_std = param<double>("init_accel_bias_std");
    o.scan_leaf = param<double>("scan_leaf");
    o.blind = param<double>("blind");
    o.max_range = param<double>("max_range");
    if (o.max_range <= o.blind) throw ConfigError("max_range", "max_range must exceed blind");
    o.map.voxel_size = param<double>("map_voxel");
    o.map.capacity = static_cast<std::size_t>(param<int>("map_capacity"));
    o.map.max_points_per_voxel = param<int>("map_points_per_voxel");
    o.map.min_point_distance = param<double>("map_min_point_distance");
    o.match.num_neighbours = param<int>("num_neighbours");
    o.match.plane_threshold = param<double>("plane_threshold");
    o.match.max_residual = param<double>("max_residual");
    o.match.point_noise = param<double>("point_noise");
    o.match.plane_fit_noise = param<double>("plane_fit_noise");
    o.match.max_iterations = param<int>("max_iterations");
    o.match.min_matched_points = param<int>("min_matched_points");
    o.match.degeneracy_threshold = param<double>("degeneracy_threshold");
    o.max_imu_gap = param<double>("max_imu_gap");
    o.gap_rate_std = param<double>("gap_rate_std");
    o.gap_accel_std = param<double>("gap_accel_std");
    o.gap_settle_time = param<double>("gap_settle_time");
    o.imu_gate.enabled = param<bool>("imu_gate");
    o.imu_gate.max_gyro_jump = param<double>("imu_max_gyro_jump");
    o.imu_gate.max_accel_jump = param<double>("imu_max_accel_jump");
    o.imu_gate.reset_gap = o.max_imu_gap;
    o.scan_timeout = param<double>("scan_timeout");
    try {
      lio_.emplace(o);
    } catch (const std::invalid_argument& e) {
      throw ConfigError(e.what());
    }
    lidar_timeout_ = Time::from_seconds(param<double>("lidar_timeout"));
    imu_timeout_ = Time::from_seconds(param<double>("imu_timeout"));
    pts_.reserve(o.max_scan_points);
    offsets_.reserve(o.max_scan_points);
  }

  void step(Time now) override {
    if (auto p = pose_.pop(); p && !lio_->initialized())
      lio_->set_initial_pose(p->position,
                             math::rotation_to_euler_zyx(p->orientation.toRotationMatrix()).z());
    while (auto c = lidar_.pop()) {
      last_scan_ = now;
      have_scan_ = true;
      pts_.clear();
      offsets_.clear();
      for (const auto& q : c->points) {
        if (pts_.size() == pts_.capacity()) break;
        pts_.emplace_back(q.x, q.y, q.z);
        offsets_.push_back(q.time_offset);
      }
      timed([&] { lio_->add_scan(c->stamp.seconds(), c->duration, pts_, offsets_); });
    }
    bool imu_now = false;
    while (auto s = imu_.pop()) {
      last_imu_ = now;
      have_imu_ = imu_now = true;
      timed([&] {
        lio_->add_imu({s->stamp.seconds(), s->angular_velocity, s->linear_acceleration});
      });
      if (!lio_->initialized()) continue;
      if (!initialized_at_) initialized_at_ = now;
      lidar_stale_ = lidar_stale(now);
      publish_state(s->stamp);
    }
    // Watchdogs, in the node's own time.
    if (initialized_at_) {
      const double h = have_step_ && now > last_step_ ? (now - last_step_).seconds() : 0.0;
      lidar_stale_ = lidar_stale(now);
      imu_stale_ = have_imu_ && now - last_imu_ > imu_timeout_;
      if (lidar_stale_) lidar_timeout_seconds_ += h;
      if (imu_stale_) imu_timeout_seconds_ += h;
      if (lidar_stale_ != was_lidar_stale_)
        log().warn("lidar watchdog: ", lidar_stale_ ? "no scan for over " : "scans back after ",
                   lidar_stale_ ? lidar_timeout_.seconds() : 0.0, lidar_stale_ ? " s" : "",
                   " at t = ", now.seconds(), " s", lidar_stale_ ? ": state flagged kUnreliable" : "");
      if (imu_stale_ != was_imu_stale_)
        log().warn("imu watchdog: ", imu_stale_ ? "no IMU sample for over " : "IMU back",
                   imu_stale_ ? imu_timeout_.seconds() : 0.0, " s at t = ", now.seconds(), " s");
      was_lidar_stale_ = lidar_stale_;
      was_imu_stale_ = imu_stale_;
      // No IMU: the last state again, flagged, with its old stamp (its age is
      // what a consumer must see).
      if (imu_stale_ && !imu_now && have_published_) republish_unreliable();
    }
    if (map_out_.connected() && initialized_at_ && lio_->map().points() > 0 &&
        (!have_map_ || now - last_map_ >= map_period_))
      publish_map(now);
    have_step_ = true;
    last_step_ = now;
  }

  void stop() override {
    const auto& h = lio_->health();
    const std::string p = name() + ".";
    set_metric(p + "scans", static_cast<double>(h.scans));
    set_metric(p + "scans_dropped", static_cast<double>(h.scans_dropped));
    set_metric(p + "scans_rejected", static_cast<double>(h.scans_rejected));
    set_metric(p + "degenerate_scans", static_cast<double>(h.degenerate_scans));
    set_metric(p + "imu_gaps", static_cast<double>(h.imu_gaps));
    set_metric(p + "imu_shocks_held", static_cast<double>(h.imu_shocks));
    set_metric(p + "scans_not_mapped", static_cast<double>(h.scans_not_mapped));
    set_metric(p + "unreliable_samples", static_cast<double>(unreliable_));
    set_metric(p + "nonfinite_dropped", static_cast<double>(nonfinite_));
    set_metric(p + "map_voxels", static_cast<double>(lio_->map().voxels()));
    set_metric(p + "map_bytes", static_cast<double>(lio_->map().bytes()));
    set_metric(p + "map_evictions", static_cast<double>(lio_->map().evictions()));
    const double n = static_cast<double>(std::max<std::uint64_t>(h.scans, 1));
    set_metric(p + "mean_matched_points", sum_matched_ / n);
    set_metric(p + "lidar_timeout_seconds", lidar_timeout_seconds_);
    set_metric(p + "imu_timeout_seconds", imu_timeout_seconds_);
    if (have_map_) set_metric(p + "map_points_published", static_cast<double>(map_published_));
  }

 private:
  template <class F>
  void timed(F&& f) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    if (!lio_->take_scan_done()) return;
    const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const auto& h = lio_->health();
    const Time stamp = Time::from_seconds(lio_->filter_time());
    publish_scalar(matched_, stamp, h.last.matched);
    publish_scalar(degeneracy_, stamp, h.last.min_eigenvalue);
    publish_scalar(iterations_, stamp, h.last.iterations);
    publish_scalar(solve_time_, stamp, dt);
    sum_matched_ += h.last.matched;
  }

  static void publish_scalar(Output<msgs::Scalar>& out, Time stamp, double v) {
    if (!out.connected() || !std::isfinite(v)) return;
    auto m = out.loan();
    m->stamp = stamp;
    m->value = v;
    out.publish(std::move(m));
  }

  void publish_state(Time stamp) {
    const State& x = lio_->output();
    auto st = state_.loan();
    st->stamp = stamp;
    st->p = x.p;
    st->v = x.v;
    st->eta = math::rotation_to_euler_zyx(x.R);
    st->omega = lio_->omega();
    st->flags = 0;
    if (lio_->unreliable()) st->flags |= msgs::BaseState::kUnreliable;
    if (lio_->degenerate()) st->flags |= msgs::BaseState::kDegenerate;
    if (lidar_stale_) st->flags |= msgs::BaseState::kUnreliable;
    if (!st->p.allFinite() || !st->v.allFinite() || !st->eta.allFinite() ||
        !st->omega.allFinite()) {
      ++nonfinite_;  // never publish NaN: the consumer keeps the previous state
      return;
    }
    if (st->flags & msgs::BaseState::kUnreliable) ++unreliable_;
    last_state_ = *st;
    have_published_ = true;
    state_.publish(std::move(st));
  }

  // The map in the world frame (allocates: a copy of up to map_capacity x
  // map_points_per_voxel points; only for a connected output).
  void publish_map(Time now) {
    lio_->map_in_world(map_pts_);
    auto m = map_out_.loan();
    m->stamp = now;
    m->duration = 0.0;
    m->points.resize(map_pts_.size());
    for (std::size_t i = 0; i < map_pts_.size(); ++i)
      m->points[i] = msgs::Point{map_pts_[i].x(), map_pts_[i].y(), map_pts_[i].z()};
    map_published_ = map_pts_.size();
    have_map_ = true;
    last_map_ = now;
    map_out_.publish(std::move(m));
  }

  bool lidar_stale(Time now) const {
    const Time since = have_scan_ ? last_scan_ : *initialized_at_;
    return now - since > lidar_timeout_;
  }

  void republish_unreliable() {
    auto st = state_.loan();
    *st = last_state_;
    st->flags |= msgs::BaseState::kUnreliable;
    ++unreliable_;
    state_.publish(std::move(st));
  }

  Input<msgs::Imu> imu_;
  Input<msgs::PointCloud> lidar_;
  Input<msgs::Pose> pose_;
  Output<msgs::BaseState> state_;
  Output<msgs::Scalar> matched_, degeneracy_, iterations_, solve_time_;
  Output<msgs::PointCloud> map_out_;
  Time map_period_, last_map_;
  bool have_map_ = false;
  std::size_t map_published_ = 0;
  std::vector<Eigen::Vector3f> map_pts_;
  std::optional<LioFilter> lio_;
  std::vector<Eigen::Vector3f> pts_;
  std::vector<float> offsets_;
  std::uint64_t unreliable_ = 0, nonfinite_ = 0;
  // Watchdogs (node time).
  Time lidar_timeout_, imu_timeout_, last_scan_, last_imu_, last_step_;
  std::optional<Time> initialized_at_;
  bool have_scan_ = false, have_imu_ = false, have_step_ = false, have_published_ = false;
  bool lidar_stale_ = false, imu_stale_ = false, was_lidar_stale_ = false, was_imu_stale_ = false;
  double lidar_timeout_seconds_ = 0.0, imu_timeout_seconds_ = 0.0;
  msgs::BaseState last_state_;
  double sum_matched_ = 0.0;
};

}  // namespace amflow::lio

AMFLOW_PLUGIN(estimator_lio, "0.1.0",
              amflow::node_type<amflow::lio::LioEstimator>("lio_estimator"));
