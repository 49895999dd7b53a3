#pragma once
/// @file
/// Assembles the MuJoCo model: platform (hexarotor + arm from
/// amflow::arm::default_arm() + gripper, camera, stick) + world + task, with
/// the per-seed randomisation of the hole and the initial state.

#include <mujoco/mujoco.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>
#include <string>
#include <vector>

#include "amflow/rng.hpp"
#include "amflow/sim/allocation.hpp"

namespace amflow::sim {

/// The models folder used when SceneConfig::models_dir is empty: the
/// environment's AMFLOW_SIM_MODELS_DIR, else the source tree it was built
/// from, else the installed data folder, else AMFLOW_DATA_PATH entries'
/// sim_mujoco/models, the first that holds hexarotor.xml.
std::string default_models_dir();

/// The names accepted by SceneConfig::world.
const std::vector<std::string>& world_names();

/// The peg-in-hole task (paper, "Experimental Setup": a 20 mm stick into a
/// 50 mm hole about 1.3 m above the ground).
struct TaskGeometry {
  double hole_diameter = 0.050;   ///< m (paper)
  double stick_diameter = 0.020;  ///< m (paper)
  /// Stick length beyond the gripper centre, m: long enough that the gripper
  /// and fingers stay clear of the wall while the tip is 30 mm deep.
  double stick_length = 0.18;
  /// Wall: an 18 mm plywood-like board would bend; 30 mm keeps the hole a
  /// short tube so that the stick can jam in it at an angle.
  double wall_thickness = 0.030;
  double wall_width = 3.0;   ///< m, along world y
  double wall_height = 2.5;  ///< m, from the ground
  /// Front face of the wall (the side the vehicle approaches), world x, m.
  double wall_x = 1.2;
  /// Nominal hole centre height, m (paper: ~1.3 m).
  double hole_height = 1.30;
  /// Insertion depth past the front face counted as success, m (2/3 of the wall).
  double success_depth = 0.020;
};

/// Where things are for one seed.
struct SceneLayout {
  Eigen::Vector3d hole_center{1.2, 0.0, 1.3};  ///< centre of the hole on the front face, world, m
  Eigen::Vector3d hole_axis{1.0, 0.0, 0.0};    ///< unit, world, pointing into the wall
  Eigen::Vector3d base_position{0.0, 0.0, 1.45};  ///< initial base position, world, m
  Eigen::Vector3d base_eta{0.0, 0.0, 0.0};        ///< initial (roll, pitch, yaw), rad, ZYX
  std::vector<double> q_arm;                      ///< initial arm joints, rad

  /// The hole frame: x along the hole axis (into the wall), z as close to up
  /// as the axis allows. What task status messages report as the target.
  Eigen::Quaterniond hole_orientation() const {
    const Eigen::Vector3d x = hole_axis.normalized();
    Eigen::Vector3d y = Eigen::Vector3d::UnitZ().cross(x);
    if (y.norm() < 1e-9) y = Eigen::Vector3d::UnitY();
    y.normalize();
    Eigen::Matrix3d R;
    R << x, y, x.cross(y);
    return Eigen::Quaterniond(R);
  }
};

/// Randomisation ranges (uniform), documented with their reasoning.
struct RandomizationRanges {
  /// Hole offset on the wall from its nominal centre, m: +/-0.3 m laterally
  /// and +/-0.1 m vertically, like moving the target board between demos.
  double hole_dy = 0.30, hole_dz = 0.10;
  /// Initial base position box: 0.9-1.3 m in front of the wall (x), +/-0.3 m
  /// laterally, 1.35-1.60 m high (the EE hangs ~0.2 m below the base).
  double base_x_min = -0.10, base_x_max = 0.30;
  double base_dy = 0.30;
  double base_z_min = 1.35, base_z_max = 1.60;
  /// Initial yaw +/-15 deg; roll and pitch start level (a vehicle in hover).
  double base_dyaw = 15.0 * 3.14159265358979323846 / 180.0;
  /// Arm joints: nominal +/-0.15 rad, clipped to the joint limits.
  double dq = 0.15;
};

/// Lighting randomisation, a domain randomisation for vision policies (off by
/// default): per seed, one of the world's lights becomes the key light from a
/// random direction, the others dim, and the whole scene's brightness and
/// colour temperature change. Demonstrations recorded under it teach a policy
/// that the rim's shading moves with the light (the outdoor field's single
/// low sun is unlike the lab's four even lamps). Uniform ranges.
struct LightingRanges {
  bool enabled = false;
  /// Every light's diffuse colour, the headlight's too, times one factor.
  double intensity_min = 0.6, intensity_max = 1.4;
  /// The key light's diffuse times U[1, key_gain_max]; every other light's
  /// times U[other_gain_min, 1].
  double key_gain_max = 2.0;
  double other_gain_min = 0.2;
  /// The key light's direction: elevation above the horizon (deg), any azimuth.
  double key_elevation_min_deg = 15.0, key_elevation_max_deg = 75.0;
  /// Colour temperature: red times (1 + t), blue times (1 - t), t in +/-tint.
  double tint = 0.15;
  /// The key light's ambient term, U[0, ambient_max] per channel (grey).
  double ambient_max = 0.15;
};

/// Applies one draw of `r` from `rng` to `m`'s lights and headlight (a
/// rendering change only: no body, geom or dynamics changes). Does nothing if
/// !r.enabled.
void randomize_lighting(mjModel* m, const LightingRanges& r, Rng& rng);

/// What to assemble.
struct SceneConfig {
  std::string world = "indoor";  ///< one of world_names()
  /// Folder with the MJCF files; empty: the source tree's models/ folder.
  std::string models_dir;
  HexarotorParams hexarotor;
  TaskGeometry task;
  RandomizationRanges ranges;
  bool randomize = true;    ///< false: the nominal layout
  LightingRanges lighting;  ///< applied from the stream "sim.lighting"
  double timestep = 0.001;  ///< physics step, s
};

/// Draws a layout from `rng` (or the nominal one if !cfg.randomize).
SceneLayout sample_layout(const SceneConfig& cfg, Rng& rng);

/// The complete MJCF text for `cfg` and `layout`. @throws std::runtime_error
/// naming the file that is missing or malformed, or listing the valid worlds.
std::string build_scene_xml(const SceneConfig& cfg, const SceneLayout& layout);

/// The pieces build_scene_xml assembles (also used for the handheld scene):
/// the inside of the world file's <mujoco> root (@throws std::runtime_error
/// listing the valid worlds, or naming a missing file), the task with the
/// wall for `layout`, and the <compiler>, <option> and <visual> elements.
std::string world_mjcf(const SceneConfig& cfg);
/// `observed`: the body the scene camera (names::kSceneCamera) turns to.
std::string task_mjcf(const SceneConfig& cfg, const SceneLayout& layout,
                      const std::string& observed);
std::string scene_header_mjcf(const SceneConfig& cfg);

/// MJCF of the arm, generated from amflow::arm::default_arm() (mount, links,
/// joints, gripper, camera, stick) and its servos. Used by build_scene_xml.
struct ArmMjcf {
  std::string bodies;     ///< goes inside the base body
  std::string actuators;  ///< goes inside <actuator>: arm joints first, then fingers
};
ArmMjcf arm_mjcf(const TaskGeometry& task);

/// MJCF of what the end-effector carries (the "ee" site, gripper palm and
/// fingers, stick, OAK-1W camera), shared by the aerial arm and the handheld
/// UMI device so that both see and touch the world identically.
struct EeMjcf {
  std::string contents;   ///< goes inside the EE body (its frame is the EE frame)
  std::string actuators;  ///< the two finger servos
};
EeMjcf ee_mjcf(const TaskGeometry& task);

/// Servo model of the arm joints (MuJoCo position actuators), documented.
struct ServoParams {
  /// Position gain, N m/rad: with the joint damping below it gives the
  /// first-order time constant damping / kp = ArmDescription::servo_time_constant
  /// (the paper's 1/k_q). 30 N m/rad saturates the 3 N m stall torque of an
  /// XM430-class servo at 0.1 rad of error, as a stiff hobby servo does.
  double kp = 30.0;
  /// Reflected rotor inertia of a ~350:1 geared servo, kg m^2.
  double armature = 0.01;
};
/// Gripper finger servo: position gain N/m and force limit N (a small soft
/// gripper driven by one micro servo).
inline constexpr double kFingerKp = 200.0;
inline constexpr double kFingerForce = 10.0;
/// Finger travel per side, m.
inline constexpr double kFingerTravel = 0.03;

/// Centre of mass of the base link, body frame, m: the battery is placed so
/// that the whole vehicle's centre of mass lies on the rotor axis of symmetry
/// (x = y = 0) with the arm at q_nominal, as builders balance real vehicles;
/// an arm hanging 0.1 m forward would otherwise cost ~60% of one rotor's
/// thrust range and saturate at ~5 deg of tilt. Computed from
/// default_arm() (link masses and COMs, FK at q_nominal) and `ee_mass`
/// (gripper, camera, stick) at the EE.
Eigen::Vector3d balanced_base_com(const HexarotorParams& p, double ee_mass);

/// Mass of the parts carried at the EE beyond the arm description: palm
/// 0.03, camera 0.02, two fingers 0.01 each, stick 0.044 (kg).
inline constexpr double kEeExtraMass = 0.03 + 0.02 + 0.02 + 0.044;

/// Owns an mjModel.
struct ModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
using ModelPtr = std::unique_ptr<mjModel, ModelDeleter>;
struct DataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};
using DataPtr = std::unique_ptr<mjData, DataDeleter>;

/// Compiles MJCF text. `origin` names the text in errors.
/// @throws std::runtime_error with MuJoCo's error text.
ModelPtr compile_mjcf(const std::string& xml, const std::string& origin);

/// Loads an MJCF file from disk. @throws std::runtime_error naming the file.
ModelPtr load_mjcf_file(const std::string& path);

/// build_scene_xml + compile_mjcf. If the assembled scene does not compile,
/// each source file is compiled alone so that the error names the bad file.
/// @throws std::runtime_error naming the file and quoting MuJoCo's error.
ModelPtr build_scene_model(const SceneConfig& cfg, const SceneLayout& layout);

/// Names used in the generated model.
namespace names {
inline constexpr const char* kBase = "base";
inline constexpr const char* kImuSite = "imu";
inline constexpr const char* kLidarSite = "lidar";
inline constexpr const char* kEeSite = "ee";
inline constexpr const char* kStickTipSite = "stick_tip";
inline constexpr const char* kCamera = "ego_cam";
/// The scene camera of the task's wall: beside and behind the approach,
/// turned towards the vehicle (MuJoCo's targetbody mode).
inline constexpr const char* kSceneCamera = "scene_cam";
inline constexpr const char* kAccelerometer = "imu_acc";
inline constexpr const char* kGyro = "imu_gyro";
inline constexpr const char* kFingerLeft = "finger_left";
inline constexpr const char* kFingerRight = "finger_right";
inline constexpr const char* kWallBody = "task_wall";
}  // namespace names

/// Geom group of the vehicle's own geoms (excluded from the LiDAR's rays).
inline constexpr int kVehicleGeomGroup = 2;

}  // namespace amflow::sim
