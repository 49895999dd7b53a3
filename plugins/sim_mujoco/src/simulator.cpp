#include "amflow/sim/simulator.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "amflow/arm/arm_description.hpp"
#include "amflow/math/rotation.hpp"

namespace amflow::sim {
namespace {

int require_id(const mjModel* m, int type, const char* name) {
  const int id = mj_name2id(m, type, name);
  if (id < 0) throw std::runtime_error(std::string("sim_mujoco: the model has no '") + name + "'");
  return id;
}

SceneLayout layout_for(const SimConfig& cfg) {
  Rng rng(Rng::derive_seed(cfg.seed, "sim.layout"));
  return sample_layout(cfg.scene, rng);
}

WindParams wind_for(const SimConfig& cfg) {
  if (cfg.wind) return *cfg.wind;
  WindParams w;
  w.enabled = cfg.scene.world == "outdoor_field";
  return w;
}

std::uint64_t stream(const SimConfig& cfg, const char* name) {
  return Rng::derive_seed(cfg.seed, name);
}

}  // namespace

Simulator::Simulator(const SimConfig& cfg)
    : cfg_(cfg),
      layout_(layout_for(cfg)),
      m_(build_scene_model(cfg.scene, layout_)),
      d_(mj_makeData(m_.get())),
      alloc_(cfg.scene.hexarotor),
      motors_(cfg.scene.hexarotor.motor_time_constant),
      wind_(std::make_unique<Wind>(wind_for(cfg), stream(cfg, "sim.wind"))),
      imu_(cfg.sensors.imu, stream(cfg, "sim.imu")),
      mocap_(cfg.sensors.mocap, stream(cfg, "sim.mocap")),
      encoders_(cfg.sensors.encoders, stream(cfg, "sim.encoders")),
      detector_(layout_.hole_center, layout_.hole_axis, 0.5 * cfg.scene.task.hole_diameter,
                cfg.scene.task.success_depth) {
  {
    Rng light_rng(stream(cfg, "sim.lighting"));
    randomize_lighting(m_.get(), cfg.scene.lighting, light_rng);
  }
  const mjModel* m = m_.get();
  base_body_ = require_id(m, mjOBJ_BODY, names::kBase);
  ee_site_ = require_id(m, mjOBJ_SITE, names::kEeSite);
  tip_site_ = require_id(m, mjOBJ_SITE, names::kStickTipSite);
  acc_adr_ = m->sensor_adr[require_id(m, mjOBJ_SENSOR, names::kAccelerometer)];
  gyro_adr_ = m->sensor_adr[require_id(m, mjOBJ_SENSOR, names::kGyro)];
  const arm::ArmDescription& arm = arm::default_arm();
  n_arm_ = arm.dof();
  const int j0 = require_id(m, mjOBJ_JOINT, arm.joints.front().name.c_str());
  arm_qpos_ = m->jnt_qposadr[j0];
  arm_dof_ = m->jnt_dofadr[j0];
  finger_act_ = require_id(m, mjOBJ_ACTUATOR, "finger_left_servo");
  dt_ns_ = static_cast<std::int64_t>(std::llround(m->opt.timestep * 1e9));
  if (cfg.sensors.enable_lidar)
    lidar_ = std::make_unique<Lidar>(m, require_id(m, mjOBJ_SITE, names::kLidarSite),
                                     cfg.sensors.lidar, stream(cfg, "sim.lidar"));
  if (cfg.sensors.enable_camera)
    camera_ = std::make_unique<CameraRenderer>(m, names::kCamera, cfg.sensors.camera);
  if (cfg.sensors.enable_scene_camera)
    scene_camera_ =
        std::make_unique<CameraRenderer>(m, names::kSceneCamera, cfg.sensors.scene_camera);
  out_.joints.position.reserve(static_cast<std::size_t>(n_arm_));
  out_.joints.velocity.reserve(static_cast<std::size_t>(n_arm_));
  out_.joints.reference.reserve(static_cast<std::size_t>(n_arm_));
  reset();
}

Simulator::~Simulator() = default;

void Simulator::reset() {
  mjModel* m = m_.get();
  mjData* d = d_.get();
  mj_resetData(m, d);
  const Eigen::Quaterniond q(math::euler_zyx_to_rotation(layout_.base_eta));
  for (int i = 0; i < 3; ++i) d->qpos[i] = layout_.base_position(i);
  d->qpos[3] = q.w();
  d->qpos[4] = q.x();
  d->qpos[5] = q.y();
  d->qpos[6] = q.z();
  cmd_ = {};
  cmd_.gripper_width = cfg_.scene.task.stick_diameter;  // closed on the stick
  // The arm starts at rest at layout_.q_arm: its servos hold references
  // past it by their gravity sag (kp (q_ref - q) = gravity torque), as
  // after a move there. The end-effector then starts exactly where the
  // handheld device starts for the same seed (whole-body FK of q_arm).
  {
    for (int i = 0; i < n_arm_; ++i)
      d->qpos[arm_qpos_ + i] = layout_.q_arm[static_cast<std::size_t>(i)];
    mj_forward(m, d);
    const double kp = ServoParams{}.kp;
    cmd_.q_ref = layout_.q_arm;
    for (int i = 0; i < n_arm_; ++i)
      cmd_.q_ref[static_cast<std::size_t>(i)] += d->qfrc_bias[arm_dof_ + i] / kp;
    for (int i = 0; i < n_arm_; ++i) d->ctrl[i] = cmd_.q_ref[static_cast<std::size_t>(i)];
    q_ref_applied_ = cmd_.q_ref;
    mj_forward(m, d);
  }
  // Motors start at the hover thrusts: the vehicle is flying at t = 0.
  last_alloc_ = allocate_command();
  motors_.reset(last_alloc_.thrusts);
  time_ns_ = 0;
  on_stand_ = cfg_.stand_time > 0.0;
  commanded_ = false;
  released_at_ = on_stand_ ? -1.0 : 0.0;
  stand_p_ = layout_.base_position;
  stand_R_ = q.toRotationMatrix();
  k_imu_ = k_mocap_ = k_joints_ = k_gt_ = k_camera_ = k_scene_ = 0;
}

void Simulator::settle_arm(const std::vector<double>& q_ref) {
  // Static equilibrium of the servos under gravity, kp (q_ref - q) = gravity
  // torque (qfrc_bias at rest), by fixed-point iteration (contracts fast:
  // the gravity stiffness is far below kp).
  const mjModel* m = m_.get();
  mjData* d = d_.get();
  const double kp = ServoParams{}.kp;
  for (int i = 0; i < n_arm_; ++i) d->qpos[arm_qpos_ + i] = q_ref[static_cast<std::size_t>(i)];
  for (int it = 0; it < 8; ++it) {
    mj_forward(m, d);
    for (int i = 0; i < n_arm_; ++i)
      d->qpos[arm_qpos_ + i] = q_ref[static_cast<std::size_t>(i)] - d->qfrc_bias[arm_dof_ + i] / kp;
  }
  for (int i = 0; i < n_arm_; ++i) d->ctrl[i] = q_ref[static_cast<std::size_t>(i)];
  mj_forward(m, d);
}

Allocation::Result Simulator::allocate_command() const {
  const mjData* d = d_.get();
  const Eigen::Matrix3d R = base_rotation();
  const Eigen::Vector3d p_w = Eigen::Map<const Eigen::Vector3d>(d->xpos + 3 * base_body_);
  const Eigen::Vector3d com_w = Eigen::Map<const Eigen::Vector3d>(d->subtree_com + 3 * base_body_);
  const double g = Eigen::Map<const Eigen::Vector3d>(m_->opt.gravity).norm();
  return alloc_.allocate(cmd_.f, cmd_.tau, R, total_mass(), R.transpose() * (com_w - p_w), g);
}

double Simulator::total_mass() const { return m_->body_subtreemass[base_body_]; }

Eigen::Matrix3d Simulator::base_rotation() const {
  return Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(d_->xmat + 9 * base_body_);
}

bool Simulator::due(std::int64_t t_ns, std::int64_t& k, double rate) {
  if (rate <= 0) return false;
  if (t_ns < activation_time(k, rate).ns) return false;
  ++k;
  return true;
}

void Simulator::set_command(const msgs::WholeBodyCommand& cmd) {
  cmd_.f = cmd.f;
  cmd_.tau = cmd.tau;
  cmd_.gripper_width = cmd.gripper_width;
  commanded_ = true;
  if (static_cast<int>(cmd.q_ref.size()) == n_arm_)
    std::copy(cmd.q_ref.begin(), cmd.q_ref.end(), cmd_.q_ref.begin());
}

void Simulator::set_kinematic_state(const Eigen::Vector3d& p, const Eigen::Quaterniond& q,
                                    const std::vector<double>& q_arm, bool arm_at_equilibrium) {
  mjData* d = d_.get();
  for (int i = 0; i < 3; ++i) d->qpos[i] = p(i);
  const Eigen::Quaterniond qn = q.normalized();
  d->qpos[3] = qn.w();
  d->qpos[4] = qn.x();
  d->qpos[5] = qn.y();
  d->qpos[6] = qn.z();
  for (int i = 0; i < n_arm_ && i < static_cast<int>(q_arm.size()); ++i) {
    d->qpos[arm_qpos_ + i] = q_arm[static_cast<std::size_t>(i)];
    cmd_.q_ref[static_cast<std::size_t>(i)] = q_arm[static_cast<std::size_t>(i)];
    q_ref_applied_[static_cast<std::size_t>(i)] = q_arm[static_cast<std::size_t>(i)];
  }
  for (int i = 0; i < m_->nv; ++i) d->qvel[i] = 0.0;
  if (arm_at_equilibrium && static_cast<int>(q_arm.size()) == n_arm_) settle_arm(q_arm);
  mj_forward(m_.get(), d);
  // The rotors already give the current command in the new state: no motor
  // lag transient (open loop, it would leave the vehicle spinning).
  motors_.reset(allocate_command().thrusts);
  detector_.update(stick_tip());
}

void Simulator::apply_controls() {
  const mjModel* m = m_.get();
  mjData* d = d_.get();
  const double dt = m->opt.timestep;
  const Eigen::Matrix3d R = base_rotation();
  const Eigen::Vector3d p_w = Eigen::Map<const Eigen::Vector3d>(d->xpos + 3 * base_body_);
  last_alloc_ = allocate_command();
  // The rotors produce the lagged thrusts; the lag then moves toward the
  // new command over this step.
  const Vector6d w_b = alloc_.wrench_of(motors_.thrusts());
  motors_.step(last_alloc_.thrusts, dt);
  Eigen::Vector3d f_w = R * w_b.head<3>();
  const Eigen::Vector3d m_origin_w = R * w_b.tail<3>();
  // xfrc_applied acts at the body's centre of mass (xipos).
  const Eigen::Vector3d ip = Eigen::Map<const Eigen::Vector3d>(d->xipos + 3 * base_body_);
  Eigen::Vector3d m_w = m_origin_w + (p_w - ip).cross(f_w);
  wind_->step(dt);
  const Eigen::Vector3d v_base(d->qvel[0], d->qvel[1], d->qvel[2]);
  f_w += wind_->drag_force(v_base);
  if (on_stand_ && time().seconds() >= cfg_.stand_time && commanded_) {
    on_stand_ = false;
    released_at_ = time().seconds();
  }
  if (on_stand_) {
    // The stand: a stiff spring-damper to the start pose (critically
    // damped, ~0.5 mm under a 2 N gust) that takes whatever the rotors and
    // the wind leave over.
    const double M = total_mass(), k = 4000.0, c = 2.0 * std::sqrt(k * M);
    const double kr = 300.0, cr = 20.0;
    f_w += -k * (p_w - stand_p_) - c * v_base;
    const Eigen::Vector3d w_body(d->qvel[3], d->qvel[4], d->qvel[5]);
    const Eigen::AngleAxisd e(stand_R_.transpose() * R);
    m_w += R * (-kr * e.angle() * e.axis() - cr * w_body);
  }
  for (int i = 0; i < 3; ++i) {
    d->xfrc_applied[6 * base_body_ + i] = f_w(i);
    d->xfrc_applied[6 * base_body_ + 3 + i] = m_w(i);
  }
  // Servo references are rate limited to the servo's maximum velocity (the
  // profile velocity of a Dynamixel-like servo), then tracked by the
  // position actuators.
  const arm::ArmDescription& arm = arm::default_arm();
  for (int i = 0; i < n_arm_; ++i) {
    const auto iu = static_cast<std::size_t>(i);
    const double step = arm.joints[iu].max_velocity * dt;
    const double target = std::clamp(cmd_.q_ref[iu], arm.joints[iu].lower, arm.joints[iu].upper);
    q_ref_applied_[iu] += std::clamp(target - q_ref_applied_[iu], -step, step);
    d->ctrl[i] = q_ref_applied_[iu];
  }
  const double finger =
      std::clamp(0.5 * (cmd_.gripper_width - cfg_.scene.task.stick_diameter), 0.0, kFingerTravel);
  d->ctrl[finger_act_] = finger;
  d->ctrl[finger_act_ + 1] = finger;
}

msgs::BaseState Simulator::base_state() const {
  msgs::BaseState s;
  s.stamp = time();
  const mjData* d = d_.get();
  for (int i = 0; i < 3; ++i) {
    s.p(i) = d->qpos[i];
    s.v(i) = d->qvel[i];          // free joint: linear velocity in world
    s.omega(i) = d->qvel[3 + i];  // free joint: angular velocity in body
  }
  const Eigen::Quaterniond q(d->qpos[3], d->qpos[4], d->qpos[5], d->qpos[6]);
  s.eta = math::rotation_to_euler_zyx(q.normalized().toRotationMatrix());
  return s;
}

Eigen::Isometry3d Simulator::ee_pose() const {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() =
      Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(d_->site_xmat + 9 * ee_site_);
  T.translation() = Eigen::Map<const Eigen::Vector3d>(d_->site_xpos + 3 * ee_site_);
  return T;
}

Eigen::Vector3d Simulator::stick_tip() const {
  return Eigen::Map<const Eigen::Vector3d>(d_->site_xpos + 3 * tip_site_);
}

const msgs::PointCloud& Simulator::lidar_scan() const {
  static const msgs::PointCloud kEmpty;
  return lidar_ ? lidar_->scan() : kEmpty;
}

void Simulator::sample_kinematic_sensors() {
  const mjData* d = d_.get();
  const Time t = time();
  const SensorConfig& sc = cfg_.sensors;
  if (lidar_) out_.lidar_new = lidar_->advance(d, t, m_->opt.timestep);
  if (due(t.ns, k_mocap_, sc.mocap.rate)) {
    const Eigen::Quaterniond q(d->qpos[3], d->qpos[4], d->qpos[5], d->qpos[6]);
    mocap_.capture(t, Eigen::Vector3d(d->qpos[0], d->qpos[1], d->qpos[2]), q);
  }
  if (auto pose = mocap_.deliver(t)) {
    out_.mocap = *pose;
    out_.mocap_new = true;
  }
  if (due(t.ns, k_joints_, sc.encoders.rate)) {
    encoders_.sample(t, d->qpos + arm_qpos_, d->qvel + arm_dof_, n_arm_, out_.joints);
    // The servos also report their goal positions (the register's counts):
    // the commanded reference, clamped to the joint range.
    const arm::ArmDescription& arm = arm::default_arm();
    const double res = encoders_.resolution();
    out_.joints.reference.resize(static_cast<std::size_t>(n_arm_));
    for (int i = 0; i < n_arm_; ++i) {
      const auto iu = static_cast<std::size_t>(i);
      const double goal = std::clamp(cmd_.q_ref[iu], arm.joints[iu].lower, arm.joints[iu].upper);
      out_.joints.reference[iu] = std::round(goal / res) * res;
    }
    out_.joints_new = true;
  }
  if (due(t.ns, k_gt_, sc.ground_truth_rate)) {
    out_.ground_truth = base_state();
    const Eigen::Isometry3d T = ee_pose();
    out_.ee_pose.stamp = t;
    out_.ee_pose.position = T.translation();
    out_.ee_pose.orientation = Eigen::Quaterniond(T.linear());
    out_.ground_truth_new = true;
  }
  if (camera_ && due(t.ns, k_camera_, sc.camera.rate)) {
    camera_->render(d_.get(), t, out_.camera);
    out_.camera_new = true;
  }
  if (scene_camera_ && due(t.ns, k_scene_, sc.scene_camera.rate)) {
    scene_camera_->render(d_.get(), t, out_.scene_camera);
    out_.scene_camera_new = true;
  }
}

const SensorOutputs& Simulator::step() {
  mjModel* m = m_.get();
  mjData* d = d_.get();
  out_.imu_new = out_.lidar_new = out_.camera_new = out_.mocap_new = out_.joints_new =
      out_.ground_truth_new = out_.scene_camera_new = false;
  // Position and velocity stages at time t: every kinematic sensor samples
  // here; then the controls; then the acceleration stage (IMU) and the
  // integration to t + dt.
  mj_step1(m, d);
  sample_kinematic_sensors();
  detector_.update(stick_tip());
  apply_controls();
  mj_step2(m, d);
  if (due(time_ns_, k_imu_, cfg_.sensors.imu.rate)) {
    const Eigen::Vector3d acc = Eigen::Map<const Eigen::Vector3d>(d->sensordata + acc_adr_);
    const Eigen::Vector3d gyr = Eigen::Map<const Eigen::Vector3d>(d->sensordata + gyro_adr_);
    out_.imu = imu_.sample(time(), gyr, acc);
    out_.imu_new = true;
  }
  time_ns_ += dt_ns_;
  return out_;
}

void Simulator::run_for(double seconds) {
  const auto n =
      static_cast<std::int64_t>(std::llround(seconds * 1e9 / static_cast<double>(dt_ns_)));
  for (std::int64_t i = 0; i < n; ++i) step();
}

}  // namespace amflow::sim
