#pragma once
/// @file
/// The simulator core: a MuJoCo model of the aerial manipulator in a world
/// with the peg-in-hole task, rotor allocation, arm servos, wind and the
/// sensors, each at its own rate with seeded noise. No engine code: the
/// sim_mujoco node wraps this class.

#include <mujoco/mujoco.h>

#include <Eigen/Geometry>
#include <memory>
#include <optional>

#include "amflow/msgs/all.hpp"
#include "amflow/sim/allocation.hpp"
#include "amflow/sim/camera.hpp"
#include "amflow/sim/imu_model.hpp"
#include "amflow/sim/lidar.hpp"
#include "amflow/sim/metrics.hpp"
#include "amflow/sim/mocap.hpp"
#include "amflow/sim/scene.hpp"
#include "amflow/sim/wind.hpp"

namespace amflow::sim {

struct SensorConfig {
  ImuNoiseParams imu;
  LidarParams lidar;
  CameraParams camera;
  MocapParams mocap;
  EncoderParams encoders;
  double ground_truth_rate = 200.0;  ///< Hz (ground truth and EE pose)
  bool enable_lidar = true;
  bool enable_camera = true;
  /// The scene camera (names::kSceneCamera): an observer beside the wall
  /// that keeps the vehicle in view, for episode videos. Not a sensor of
  /// the robot; off unless asked for (it costs a render per frame).
  bool enable_scene_camera = false;
  CameraParams scene_camera{480, 360, 20.0};
};

struct SimConfig {
  SceneConfig scene;
  SensorConfig sensors;
  /// Wind; unset: steady wind + gusts in outdoor_field, still air indoors.
  std::optional<WindParams> wind;
  /// Run seed: every random stream (layout, each sensor, wind) derives from it.
  std::uint64_t seed = 0;
  /// Seconds the vehicle rests on its launch stand at the start (pose held
  /// by a stiff spring-damper, motors at hover thrust: the IMU sees rest,
  /// as before a take-off). With a value > 0 it is also held until the first
  /// command arrives, so a controller that waits for its estimator (LIO's
  /// static alignment) takes over a vehicle at rest. 0: flying at t = 0.
  double stand_time = 0.0;
};

/// What the last step() produced. A flag is true if that message is new in
/// this step; the message stays valid until the next one of its kind.
struct SensorOutputs {
  bool imu_new = false, lidar_new = false, camera_new = false, mocap_new = false,
       joints_new = false, ground_truth_new = false, scene_camera_new = false;
  msgs::Imu imu;
  msgs::Image camera;
  msgs::Image scene_camera;
  msgs::Pose mocap;         ///< world_T_base, stamped at capture
  msgs::JointState joints;  ///< arm joints from the base, encoder readings
  msgs::BaseState ground_truth;
  msgs::Pose ee_pose;  ///< world_T_ee, true (with ground_truth)
};

class Simulator {
 public:
  /// Builds the scene for `cfg.seed`. @throws std::runtime_error for a bad
  /// world name, a missing/invalid model file, or no GL for the camera.
  explicit Simulator(const SimConfig& cfg);
  ~Simulator();
  Simulator(const Simulator&) = delete;
  Simulator& operator=(const Simulator&) = delete;

  /// Command for the next steps: f (world, N, besides gravity), tau (body,
  /// N m), q_ref (rad; ignored unless it has dof() entries), gripper width (m).
  /// @note real-time safe.
  void set_command(const msgs::WholeBodyCommand& cmd);
  /// Advances one physics step. @note does not allocate after the first scans.
  const SensorOutputs& step();
  /// Steps until the time reaches `seconds` more (rounded to whole steps).
  void run_for(double seconds);

  /// Sets the state kinematically (zero velocity) and recomputes the
  /// kinematics: scripted motions for tests. The arm servos' references are
  /// set to `q_arm` too. With `arm_at_equilibrium` the joints are put where
  /// the servos holding references `q_arm` settle under gravity (the sag).
  /// The motors are set to the thrusts of the current command in the new
  /// state (no lag transient).
  void set_kinematic_state(const Eigen::Vector3d& p, const Eigen::Quaterniond& q,
                           const std::vector<double>& q_arm, bool arm_at_equilibrium = false);

  Time time() const { return Time{time_ns_}; }
  double timestep() const { return m_->opt.timestep; }
  const SensorOutputs& outputs() const { return out_; }
  const msgs::PointCloud& lidar_scan() const;
  /// True while the vehicle is held on its launch stand (SimConfig::stand_time).
  bool on_stand() const { return on_stand_; }
  /// Time the vehicle left its stand, s (0 without a stand, < 0 while on it).
  double released_at() const { return released_at_; }
  /// True state now.
  msgs::BaseState base_state() const;
  Eigen::Isometry3d ee_pose() const;
  Eigen::Vector3d stick_tip() const;
  double total_mass() const;
  int dof() const { return n_arm_; }

  const SceneLayout& layout() const { return layout_; }
  /// The arm servos' current references, rad (at start: layout().q_arm plus
  /// the gravity sag, so that the joints rest at q_arm).
  const std::vector<double>& arm_reference() const { return cmd_.q_ref; }
  const Allocation& allocation() const { return alloc_; }
  const MotorBank& motors() const { return motors_; }
  const Allocation::Result& last_allocation() const { return last_alloc_; }
  InsertionDetector& task() { return detector_; }
  Wind& wind() { return *wind_; }
  Lidar* lidar() { return lidar_.get(); }
  CameraRenderer* camera() { return camera_.get(); }
  const mjModel* model() const { return m_.get(); }
  mjData* data() { return d_.get(); }

 private:
  void reset();
  void settle_arm(const std::vector<double>& q_ref);
  Allocation::Result allocate_command() const;
  void apply_controls();
  void sample_kinematic_sensors();
  Eigen::Matrix3d base_rotation() const;
  static bool due(std::int64_t t_ns, std::int64_t& k, double rate);

  SimConfig cfg_;
  SceneLayout layout_;
  ModelPtr m_;
  DataPtr d_;
  Allocation alloc_;
  MotorBank motors_;
  Allocation::Result last_alloc_;
  std::unique_ptr<Wind> wind_;
  ImuModel imu_;
  MocapModel mocap_;
  EncoderModel encoders_;
  std::unique_ptr<Lidar> lidar_;
  std::unique_ptr<CameraRenderer> camera_;
  std::unique_ptr<CameraRenderer> scene_camera_;
  InsertionDetector detector_;
  msgs::WholeBodyCommand cmd_;
  std::vector<double> q_ref_applied_;
  SensorOutputs out_;
  std::int64_t time_ns_ = 0, dt_ns_ = 0;
  std::int64_t k_imu_ = 0, k_mocap_ = 0, k_joints_ = 0, k_gt_ = 0, k_camera_ = 0, k_scene_ = 0;
  int n_arm_ = 0;
  bool on_stand_ = false, commanded_ = false;
  double released_at_ = 0.0;
  Eigen::Vector3d stand_p_ = Eigen::Vector3d::Zero();
  Eigen::Matrix3d stand_R_ = Eigen::Matrix3d::Identity();
  int base_body_ = -1, ee_site_ = -1, tip_site_ = -1, acc_adr_ = -1, gyro_adr_ = -1;
  int arm_qpos_ = -1, arm_dof_ = -1, finger_act_ = -1;
};

}  // namespace amflow::sim
