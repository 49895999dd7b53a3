#pragma once
/// @file
/// The handheld UMI device in the simulated world: the aerial end-effector's
/// gripper, OAK-1W camera and stick (the same MJCF, sim::ee_mjcf) on a free
/// body that a human hand moves, without the drone. The hand is a mocap
/// target pulling the device through a stiff weld constraint, so the device
/// follows the demonstrator's poses yet yields to contacts with the wall and
/// the hole's rim (a kinematic body would pass through them). Gravity on the
/// device is cancelled (the hand carries it). Same worlds, same per-seed hole
/// randomisation and the same initial EE poses as the aerial simulator.

#include <mujoco/mujoco.h>

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>

#include "amflow/msgs/image.hpp"
#include "amflow/msgs/pose.hpp"
#include "amflow/sim/camera.hpp"
#include "amflow/sim/scene.hpp"
#include "amflow/task/metrics.hpp"

namespace amflow::sim {

struct HandheldConfig {
  /// World, task geometry and randomisation ranges (hexarotor fields unused).
  SceneConfig scene;
  CameraParams camera;
  bool enable_camera = true;
  double pose_rate = 200.0;  ///< Hz: EE pose, gripper width and task state
  /// Time constant of the hand's weld constraint, s: 20 ms is a firm grip
  /// (a 1 cm lag at 0.5 m/s) that still lets the rim push the stick aside.
  double grip_time_constant = 0.02;
  /// Run seed: the layout uses the aerial simulator's stream ("sim.layout"),
  /// so a seed puts the hole at the same place in both embodiments.
  std::uint64_t seed = 0;
};

/// What the last step() produced (flags true when new in this step).
struct HandheldOutputs {
  bool camera_new = false, pose_new = false;
  msgs::Image camera;
  msgs::Pose ee_pose;          ///< world_T_ee, true
  double gripper_width = 0.0;  ///< m, measured between the finger pads' inner faces minus clearance
};

class HandheldSimulator {
 public:
  /// @throws std::runtime_error for a bad world, a missing model file or no GL.
  explicit HandheldSimulator(const HandheldConfig& cfg);
  ~HandheldSimulator();
  HandheldSimulator(const HandheldSimulator&) = delete;
  HandheldSimulator& operator=(const HandheldSimulator&) = delete;

  /// Where the hand holds the device next (world_T_ee) and the gripper
  /// width command, m. @note real-time safe.
  void set_target(const Eigen::Isometry3d& world_T_ee, double gripper_width);
  /// One physics step: sensors sample at the current time, then the step.
  const HandheldOutputs& step();

  Time time() const { return Time{time_ns_}; }
  double timestep() const { return m_->opt.timestep; }
  Eigen::Isometry3d ee_pose() const;
  Eigen::Vector3d stick_tip() const;
  double gripper_width() const;
  /// The EE pose at t = 0: the aerial vehicle's initial EE pose for this seed.
  const Eigen::Isometry3d& initial_ee() const { return ee0_; }
  const SceneLayout& layout() const { return layout_; }
  task::InsertionDetector& task() { return detector_; }
  const mjModel* model() const { return m_.get(); }
  mjData* data() { return d_.get(); }

 private:
  void reset();
  void sample_sensors();

  HandheldConfig cfg_;
  SceneLayout layout_;
  Eigen::Isometry3d ee0_ = Eigen::Isometry3d::Identity();
  ModelPtr m_;
  DataPtr d_;
  std::unique_ptr<CameraRenderer> camera_;
  task::InsertionDetector detector_;
  HandheldOutputs out_;
  Eigen::Isometry3d target_ = Eigen::Isometry3d::Identity();
  double width_cmd_ = 0.0;
  std::int64_t time_ns_ = 0, dt_ns_ = 0, k_camera_ = 0, k_pose_ = 0;
  int body_ = -1, mocap_ = -1, ee_site_ = -1, tip_site_ = -1, finger_act_ = -1, finger_qpos_ = -1;
};

/// The complete MJCF of the handheld scene (world + task + device) with the
/// device and the hand at `ee0`. @throws std::runtime_error like build_scene_xml.
std::string build_handheld_xml(const HandheldConfig& cfg, const SceneLayout& layout,
                               const Eigen::Isometry3d& ee0);

}  // namespace amflow::sim
