// The estimator_mocap plugin: motion capture plus IMU into the BaseState the
// controllers use (indoors), so that indoor and outdoor pipelines differ by
// this one node (outdoors: the LiDAR-inertial estimator).
#include "amflow/math/rotation.hpp"
#include "amflow/msgs/all.hpp"
#include "amflow/plugin.hpp"
#include "mocap_imu_filter.hpp"

namespace amflow::estimation {

class MocapEstimator final : public Node {
 public:
  static void describe(NodeSpec& s) {
    s.doc(
         "Fuses motion-capture poses (late by their latency) with the IMU: per-axis Kalman filter "
         "on position, velocity and accelerometer bias driven by the IMU, attitude from the gyro "
         "pulled to the mocap orientation with gyro-bias estimation. Publishes the base state at "
         "the IMU rate (trigger it on `imu`); flags it unreliable before the first pose and when "
         "poses stop arriving.")
        .input<msgs::Imu>("imu", "IMU samples, body frame", InputOptions{.queue = 16})
        .input<msgs::Pose>("mocap", "world_T_base from motion capture, stamped at capture",
                           InputOptions{.queue = 8})
        .output<msgs::BaseState>("state", "p, v (world), eta (ZYX), omega (body)");
    s.param("accel_noise", 0.05, "accelerometer noise as process noise").unit("m/s^2").min(1e-6);
    s.param("accel_bias_walk", 1e-3, "accelerometer bias random walk").unit("m/s^2/sqrt(s)").min(0.0);
    s.param("mocap_position_noise", 0.001, "mocap position noise (std)").unit("m").min(1e-6);
    s.param("attitude_time_constant", 0.05, "attitude pull to the mocap orientation").unit("s").min(1e-3);
    s.param("gyro_bias_time_constant", 5.0, "gyro bias estimation").unit("s").min(1e-2);
    s.param("mocap_timeout", 0.2, "no pose for this long: the state is flagged unreliable").unit("s").min(1e-3);
  }

  void configure() override {
    imu_ = input<msgs::Imu>("imu");
    mocap_ = input<msgs::Pose>("mocap");
    out_ = output<msgs::BaseState>("state");
    MocapImuParams p;
    p.accel_noise = param<double>("accel_noise");
    p.accel_bias_walk = param<double>("accel_bias_walk");
    p.mocap_position_noise = param<double>("mocap_position_noise");
    p.attitude_time_constant = param<double>("attitude_time_constant");
    p.gyro_bias_time_constant = param<double>("gyro_bias_time_constant");
    filter_ = MocapImuFilter(p);
    timeout_ = Time::from_seconds(param<double>("mocap_timeout"));
  }

  void step(Time) override {
    // Poses first (they refer to the past), then the IMU samples in order.
    while (auto m = mocap_.pop()) filter_.mocap(m->stamp, m->position, m->orientation);
    while (auto s = imu_.pop()) {
      filter_.imu(s->stamp, s->angular_velocity, s->linear_acceleration);
      if (!filter_.initialized()) continue;
      const auto& x = filter_.estimate();
      auto st = out_.loan();
      st->stamp = s->stamp;
      st->p = x.p;
      st->v = x.v;
      st->eta = math::rotation_to_euler_zyx(x.R);
      st->omega = x.omega;
      st->flags = (s->stamp - filter_.last_mocap()) > timeout_ ? msgs::BaseState::kUnreliable : 0u;
      if (st->flags) ++unreliable_;
      out_.publish(std::move(st));
    }
  }

  void stop() override { set_metric(name() + ".unreliable_samples", static_cast<double>(unreliable_)); }

 private:
  Input<msgs::Imu> imu_;
  Input<msgs::Pose> mocap_;
  Output<msgs::BaseState> out_;
  MocapImuFilter filter_;
  Time timeout_;
  std::uint64_t unreliable_ = 0;
};

}  // namespace amflow::estimation

AMFLOW_PLUGIN(estimator_mocap, "0.1.0",
              amflow::node_type<amflow::estimation::MocapEstimator>("mocap_estimator"));
