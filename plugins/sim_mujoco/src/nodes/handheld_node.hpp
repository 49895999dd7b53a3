#pragma once
// The handheld_sim node: a thin node over amflow::sim::HandheldSimulator. The
// device follows the EePlan it receives (a demonstrator's or a policy's), as
// a person holding the UMI gripper would.
#include <limits>
#include <memory>
#include <optional>

#include "amflow/math/plan_sampling.hpp"
#include "amflow/math/rotation.hpp"
#include "amflow/msgs/all.hpp"
#include "amflow/node.hpp"
#include "amflow/sim/handheld.hpp"
#include "task_status.hpp"

namespace amflow::sim {

class HandheldSim final : public Node {
 public:
  static void describe(NodeSpec& s) {
    s.doc(
         "MuJoCo simulation of the handheld UMI device (the aerial end-effector's gripper, "
         "OAK-1W camera and stick, without the drone) held by a hand that follows an EE plan, "
         "with the peg-in-hole task: the same worlds, hole randomisation and initial EE poses as "
         "mujoco_sim for the same seed. The hand pulls the device through a stiff weld, so the "
         "stick still collides with the wall and the rim.")
        .default_rate(1000.0);
    s.input<msgs::EePlan>("ee_plan", "where the hand moves the device (sampled every physics step)",
                          InputOptions{.required = false, .feedthrough = false});
    s.output<msgs::Image>("camera", "egocentric RGB8 image (OAK-1W-like, ~120 deg diagonal)");
    s.output<msgs::Pose>("ee_pose", "true world_T_ee");
    s.output<msgs::Scalar>("gripper", "measured gripper width, m", {.unit = "m"});
    s.output<msgs::TaskStatus>("task",
                               "true task state: success (latched), insertion depth, hole frame "
                               "(x into the wall), stick tip");
    std::vector<std::string> worlds = world_names();
    s.param("world", "indoor", "world to simulate").choices(worlds);
    s.param("models_dir", "", "folder with the MJCF files (empty: the built-in models)");
    s.param("timestep", 0.001, "physics step").unit("s").range(1e-4, 0.01);
    s.param("enable_camera", true, "render the egocentric camera");
    s.param("camera_width", 96, "image width").unit("px").range(8, 1024);
    s.param("camera_height", 96, "image height").unit("px").range(8, 1024);
    s.param("camera_rate", 10.0, "camera frame rate").unit("Hz").range(0.1, 120);
    s.param("pose_rate", 200.0, "rate of ee_pose, gripper and task").unit("Hz").range(1, 1000);
    s.param("grip_time_constant", 0.02, "time constant of the hand's grip (weld constraint)")
        .unit("s")
        .range(0.002, 1.0);
    s.param("randomize", true, "randomise the hole and the initial EE pose from the run seed");
    s.param("light_randomization", false,
            "randomise the lighting from the run seed (a key light from a random direction, "
            "brightness, colour temperature): domain randomisation for vision policies");
  }

  void configure() override {
    HandheldConfig c;
    c.seed = context().seed();
    c.scene.world = param<std::string>("world");
    if (!param<std::string>("models_dir").empty())
      c.scene.models_dir = context().resolve_path("models_dir");
    c.scene.timestep = param<double>("timestep");
    c.scene.randomize = param<bool>("randomize");
    c.scene.lighting.enabled = param<bool>("light_randomization");
    c.enable_camera = param<bool>("enable_camera");
    c.camera.width = param<int>("camera_width");
    c.camera.height = param<int>("camera_height");
    c.camera.rate = param<double>("camera_rate");
    c.pose_rate = param<double>("pose_rate");
    c.grip_time_constant = param<double>("grip_time_constant");
    const double physics_rate = 1.0 / c.scene.timestep;
    for (const char* key : {"camera_rate", "pose_rate"})
      if (param<double>(key) > physics_rate * (1.0 + 1e-9))
        throw ConfigError(key, std::string(key) + " = " + std::to_string(param<double>(key)) +
                                   " Hz is above the physics rate " + std::to_string(physics_rate) +
                                   " Hz: lower it or the timestep");
    try {
      sim_ = std::make_unique<HandheldSimulator>(c);
    } catch (const std::runtime_error& e) {
      throw ConfigError(param<std::string>("models_dir").empty() ? "world" : "models_dir",
                        e.what());
    }
    plan_ = input<msgs::EePlan>("ee_plan");
    camera_ = output<msgs::Image>("camera");
    ee_ = output<msgs::Pose>("ee_pose");
    gripper_ = output<msgs::Scalar>("gripper");
    task_ = output<msgs::TaskStatus>("task");
    width_ = c.scene.task.stick_diameter;
  }

  void step(Time now) override {
    const auto plan = plan_.connected() ? plan_.latest() : nullptr;
    while (sim_->time() <= now) {
      if (plan) {
        const math::EeTarget target = math::sample_plan(*plan, sim_->time());
        if (target.valid)
          sim_->set_target(math::to_isometry(target.position, target.orientation),
                           target.gripper_width);
      }
      const HandheldOutputs& o = sim_->step();
      if (!inserted_at_ && sim_->task().success()) inserted_at_ = sim_->time();
      if (o.camera_new) camera_.publish(o.camera);
      if (o.pose_new) {
        ee_.publish(o.ee_pose);
        auto g = gripper_.loan();
        g->stamp = o.ee_pose.stamp;
        g->value = o.gripper_width;
        gripper_.publish(std::move(g));
        if (task_.connected()) publish_task(o.ee_pose.stamp);
      }
    }
  }

  void stop() override {
    if (!sim_) return;
    set_metric(name() + ".inserted", sim_->task().success() ? 1.0 : 0.0);
    set_metric(name() + ".insertion_time",
               inserted_at_ ? inserted_at_->seconds() : std::numeric_limits<double>::quiet_NaN());
  }

 private:
  void publish_task(Time stamp) {
    auto t = task_.loan();
    fill_task_status(*sim_, stamp, *t);
    task_.publish(std::move(t));
  }

  std::unique_ptr<HandheldSimulator> sim_;
  double width_ = 0.02;
  std::optional<Time> inserted_at_;
  Input<msgs::EePlan> plan_;
  Output<msgs::Image> camera_;
  Output<msgs::Pose> ee_;
  Output<msgs::Scalar> gripper_;
  Output<msgs::TaskStatus> task_;
};

}  // namespace amflow::sim
