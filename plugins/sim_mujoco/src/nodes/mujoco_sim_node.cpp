// The sim_mujoco plugin: a thin node over amflow::sim::Simulator. It steps
// physics up to the engine's time at each activation and publishes every
// sensor message that became due in between (stamped with its own sample
// time).
#include <memory>

#include "amflow/arm/arm_description.hpp"
#include "amflow/msgs/all.hpp"
#include "amflow/plugin.hpp"
#include "amflow/sim/simulator.hpp"
#include "command_check.hpp"
#include "handheld_node.hpp"
#include "task_status.hpp"

namespace amflow::sim {

class MujocoSim final : public Node {
 public:
  static void describe(NodeSpec& s) {
    s.doc(
         "MuJoCo simulation of the hexarotor aerial manipulator with the peg-in-hole task: "
         "rotor allocation, arm servos, wind, and IMU, LiDAR, motion capture, joint encoders, "
         "egocentric camera and ground truth, each at its own rate with seeded noise.")
        .default_rate(1000.0);
    s.input<msgs::WholeBodyCommand>("command",
                                    "whole-body command u = [f (world), tau (body), q_ref]",
                                    InputOptions{.required = false, .feedthrough = false});
    s.output<msgs::Imu>("imu", "IMU sample, body frame (BMI088-like noise)");
    s.output<msgs::PointCloud>("lidar", "Mid-360-like scan, LiDAR frame, per-point time offsets");
    s.output<msgs::Pose>("mocap",
                         "world_T_base from motion capture (noise, latency; stamp = capture)");
    s.output<msgs::JointState>("joints", "arm joint encoders, from the base");
    s.output<msgs::Image>("camera", "egocentric RGB8 image (OAK-1W-like, ~120 deg diagonal)");
    s.output<msgs::Image>(
        "scene_camera",
        "an observer's view of the vehicle, arm and wall from beside the approach (for episode "
        "videos, not a robot's sensor); rendered only when something consumes it");
    s.output<msgs::BaseState>("ground_truth", "true base state");
    s.output<msgs::Pose>("ee_pose", "true world_T_ee");
    s.output<msgs::TaskStatus>(
        "task",
        "true task state: success (latched), insertion depth, hole frame "
        "(x into the wall), stick tip; evaluation and scripted references only");
    std::vector<std::string> worlds = world_names();
    s.param("world", "indoor", "world to simulate").choices(worlds);
    s.param("models_dir", "", "folder with the MJCF files (empty: the built-in models)");
    s.param("timestep", 0.001, "physics step").unit("s").range(1e-4, 0.01);
    s.param("enable_lidar", true, "simulate the LiDAR");
    s.param("enable_camera", true, "render the egocentric camera");
    s.param("camera_width", 96, "image width").unit("px").range(8, 1024);
    s.param("camera_height", 96, "image height").unit("px").range(8, 1024);
    s.param("camera_rate", 15.0, "camera frame rate").unit("Hz").range(0.1, 120);
    s.param("scene_camera_width", 480, "scene camera image width").unit("px").range(16, 1920);
    s.param("scene_camera_height", 360, "scene camera image height").unit("px").range(16, 1080);
    s.param("scene_camera_rate", 20.0, "scene camera frame rate").unit("Hz").range(0.1, 120);
    s.param("lidar_rate", 10.0, "LiDAR scan rate").unit("Hz").range(0.1, 50);
    s.param("imu_rate", 200.0, "IMU rate").unit("Hz").range(1, 1000);
    s.param("imu_noise_scale", 1.0,
            "scales the IMU's white noise and bias random walks (BMI088 values); 0: none")
        .range(0.0, 100.0);
    s.param("imu_bias_scale", 1.0,
            "scales the IMU's turn-on biases (0.1 deg/s, 5 mg per axis); 0: none. Both 0: an "
            "ideal IMU, to tell an estimator's own errors from its sensors'")
        .range(0.0, 100.0);
    s.param("mocap_rate", 100.0, "motion-capture rate").unit("Hz").range(1, 1000);
    s.param("mocap_latency", 0.01, "motion-capture latency").unit("s").range(0, 1);
    s.param("wind", "auto", "wind: auto (outdoor only), on or off").choices({"auto", "on", "off"});
    s.param("randomize", true, "randomise hole, initial pose and arm pose from the run seed");
    s.param("light_randomization", false,
            "randomise the lighting from the run seed (a key light from a random direction, "
            "brightness, colour temperature): domain randomisation for vision policies");
    s.param("stand_time", 0.0,
            "the vehicle rests on its launch stand this long at the start (pose held, IMU at "
            "rest), and with a value > 0 until the first command too: an estimator can align "
            "at rest before its controller takes over. 0: flying at t = 0")
        .unit("s")
        .range(0.0, 60.0);
    const CommandBounds cb;
    s.param("max_command_force", cb.max_force,
            "a command whose |f| (gravity excluded) exceeds this is bad: counted in "
            "sim.bad_commands and not applied (the last good one stays); default: about what six "
            "15 N rotors give beyond the weight")
        .unit("N")
        .range(0.0, 1e4);
    s.param("max_command_torque", cb.max_torque, "the same for |tau|").unit("N m").range(0.0, 1e4);
    s.param("joint_reference_margin", 0.35,
            "q_ref may exceed the joint limits by this (a controller offsets its goals by the "
            "servos' gravity sag, wbmpc by up to 0.3 rad); beyond, the command is bad")
        .unit("rad")
        .range(0.0, 10.0);
  }

  void configure() override {
    SimConfig c;
    c.seed = context().seed();
    c.scene.world = param<std::string>("world");
    if (!param<std::string>("models_dir").empty())
      c.scene.models_dir = context().resolve_path("models_dir");
    c.scene.timestep = param<double>("timestep");
    c.scene.randomize = param<bool>("randomize");
    c.scene.lighting.enabled = param<bool>("light_randomization");
    c.stand_time = param<double>("stand_time");
    c.sensors.enable_lidar = param<bool>("enable_lidar");
    c.sensors.enable_camera = param<bool>("enable_camera");
    c.sensors.camera.width = param<int>("camera_width");
    c.sensors.camera.height = param<int>("camera_height");
    c.sensors.camera.rate = param<double>("camera_rate");
    // Rendered only for a consumer (an episode video's tap or a node):
    // wiring is done before configure().
    scene_camera_ = output<msgs::Image>("scene_camera");
    c.sensors.enable_scene_camera = scene_camera_.connected();
    c.sensors.scene_camera.width = param<int>("scene_camera_width");
    c.sensors.scene_camera.height = param<int>("scene_camera_height");
    c.sensors.scene_camera.rate = param<double>("scene_camera_rate");
    c.sensors.lidar.rate = param<double>("lidar_rate");
    c.sensors.imu.rate = param<double>("imu_rate");
    {
      ImuNoiseParams& n = c.sensors.imu;
      const double k = param<double>("imu_noise_scale"), b = param<double>("imu_bias_scale");
      n.gyro_noise_density *= k;
      n.accel_noise_density *= k;
      n.gyro_bias_random_walk *= k;
      n.accel_bias_random_walk *= k;
      n.gyro_turn_on_bias *= b;
      n.accel_turn_on_bias *= b;
    }
    c.sensors.mocap.rate = param<double>("mocap_rate");
    c.sensors.mocap.latency = param<double>("mocap_latency");
    const std::string wind = param<std::string>("wind");
    if (wind != "auto") {
      WindParams w;
      w.enabled = wind == "on";
      c.wind = w;
    }
    // Every sensor samples on physics steps: a rate above the physics rate
    // cannot be served (it would silently alias to the step rate).
    const double physics_rate = 1.0 / c.scene.timestep;
    for (const char* key :
         {"imu_rate", "mocap_rate", "lidar_rate", "camera_rate", "scene_camera_rate"}) {
      const double r = param<double>(key);
      if (r > physics_rate * (1.0 + 1e-9))
        throw ConfigError(key, std::string(key) + " = " + std::to_string(r) +
                                   " Hz is above the physics rate " + std::to_string(physics_rate) +
                                   " Hz (timestep " + std::to_string(c.scene.timestep) +
                                   " s): lower it or the timestep");
    }
    try {
      sim_ = std::make_unique<Simulator>(c);
    } catch (const std::runtime_error& e) {
      // A model problem is the fault of the folder or the world chosen.
      throw ConfigError(param<std::string>("models_dir").empty() ? "world" : "models_dir",
                        e.what());
    }
    command_ = input<msgs::WholeBodyCommand>("command");
    bounds_.max_force = param<double>("max_command_force");
    bounds_.max_torque = param<double>("max_command_torque");
    const double margin = param<double>("joint_reference_margin");
    for (const auto& j : arm::default_arm().joints) {
      bounds_.q_lower.push_back(j.lower - margin);
      bounds_.q_upper.push_back(j.upper + margin);
    }
    imu_ = output<msgs::Imu>("imu");
    lidar_ = output<msgs::PointCloud>("lidar");
    mocap_ = output<msgs::Pose>("mocap");
    joints_ = output<msgs::JointState>("joints");
    camera_ = output<msgs::Image>("camera");
    gt_ = output<msgs::BaseState>("ground_truth");
    ee_ = output<msgs::Pose>("ee_pose");
    task_ = output<msgs::TaskStatus>("task");
  }

  void step(Time now) override {
    if (command_.connected() && command_.updated())
      if (auto cmd = command_.latest()) {
        if (const char* why = command_problem(*cmd, bounds_)) {
          // Keep simulating with the last good command.
          if (bad_commands_++ == 0)
            log().warn("bad command at t = ", now.seconds(), " s (", why,
                       "): not applied; counted in ", name(), ".bad_commands");
        } else {
          sim_->set_command(*cmd);
        }
      }
    while (sim_->time() <= now) {
      const SensorOutputs& o = sim_->step();
      if (o.imu_new) imu_.publish(o.imu);
      if (o.lidar_new) lidar_.publish(sim_->lidar_scan());
      if (o.mocap_new) mocap_.publish(o.mocap);
      if (o.joints_new) joints_.publish(o.joints);
      if (o.camera_new) camera_.publish(o.camera);
      if (o.scene_camera_new) scene_camera_.publish(o.scene_camera);
      if (o.ground_truth_new) {
        gt_.publish(o.ground_truth);
        ee_.publish(o.ee_pose);
        if (task_.connected()) publish_task(o.ground_truth.stamp);
      }
    }
  }

  void stop() override {
    if (sim_) set_metric(name() + ".inserted", sim_->task().success() ? 1.0 : 0.0);
    set_metric(name() + ".bad_commands", static_cast<double>(bad_commands_));
    if (sim_ && param<double>("stand_time") > 0.0)
      set_metric(name() + ".released_at", sim_->released_at());
  }

 private:
  void publish_task(Time stamp) {
    auto t = task_.loan();
    fill_task_status(*sim_, stamp, *t);
    task_.publish(std::move(t));
  }

  std::unique_ptr<Simulator> sim_;
  Input<msgs::WholeBodyCommand> command_;
  CommandBounds bounds_;
  std::uint64_t bad_commands_ = 0;
  Output<msgs::Imu> imu_;
  Output<msgs::PointCloud> lidar_;
  Output<msgs::Pose> mocap_;
  Output<msgs::JointState> joints_;
  Output<msgs::Image> camera_;
  Output<msgs::Image> scene_camera_;
  Output<msgs::BaseState> gt_;
  Output<msgs::Pose> ee_;
  Output<msgs::TaskStatus> task_;
};

}  // namespace amflow::sim

AMFLOW_PLUGIN(sim_mujoco, "0.1.0", amflow::node_type<amflow::sim::MujocoSim>("mujoco_sim"),
              amflow::node_type<amflow::sim::HandheldSim>("handheld_sim"));
