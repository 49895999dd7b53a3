#include "amflow/sim/handheld.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "amflow/arm/arm_description.hpp"
#include "amflow/rng.hpp"

#include "mjcf_text.hpp"

namespace amflow::sim {
namespace {

using mjcf::num;

std::string pose_attrs(const Eigen::Isometry3d& T) {
  const Eigen::Quaterniond q(T.linear());
  const Eigen::Vector3d& p = T.translation();
  return "pos=\"" + num(p.x()) + " " + num(p.y()) + " " + num(p.z()) + "\" quat=\"" + num(q.w()) +
         " " + num(q.x()) + " " + num(q.y()) + " " + num(q.z()) + "\"";
}

int require_id(const mjModel* m, int type, const char* name) {
  const int id = mj_name2id(m, type, name);
  if (id < 0)
    throw std::runtime_error(std::string("sim_mujoco handheld: the model has no '") + name + "'");
  return id;
}

}  // namespace

std::string build_handheld_xml(const HandheldConfig& cfg, const SceneLayout& layout,
                               const Eigen::Isometry3d& ee0) {
  const std::string world = world_mjcf(cfg.scene);
  const std::string task = task_mjcf(cfg.scene, layout, "handheld");
  const EeMjcf ee = ee_mjcf(cfg.scene.task);
  std::ostringstream s;
  s << "<mujoco model=\"amflow_handheld_" << cfg.scene.world << "\">\n"
    << scene_header_mjcf(cfg.scene)
    // The same geom classes and materials as the aerial platform's EE
    // (models/hexarotor.xml): the camera sees the same gripper and stick.
    << "<default><default class=\"vehicle\"><geom group=\"2\" contype=\"2\" conaffinity=\"1\" "
       "condim=\"3\" friction=\"0.6 0.005 0.0001\"/><site group=\"2\"/>"
       "<default class=\"vehicle_visual\"><geom contype=\"0\" conaffinity=\"0\"/></default>"
       "</default></default>\n"
    << "<asset><material name=\"lidar_body\" rgba=\"0.2 0.2 0.22 1\"/>"
       "<material name=\"stick\" rgba=\"0.85 0.75 0.5 1\"/>"
       "<material name=\"gripper\" rgba=\"0.25 0.25 0.25 1\"/></asset>\n"
    << world << task << "<worldbody>\n"
    << "<body name=\"hand_target\" mocap=\"true\" " << pose_attrs(ee0) << "/>\n"
    << "<body name=\"handheld\" " << pose_attrs(ee0) << " childclass=\"vehicle\">\n"
    << "<freejoint name=\"handheld_free\"/>\n"
    // The UMI handle and grip the hand holds (inside the hand, no contacts).
    << "<geom name=\"umi_handle\" class=\"vehicle_visual\" type=\"capsule\" "
       "fromto=\"-0.06 0 -0.02 -0.09 0 -0.12\" size=\"0.015\" material=\"gripper\" mass=\"0.1\"/>\n"
    << ee.contents << "</body>\n</worldbody>\n"
    << "<equality><weld name=\"hand_grip\" body1=\"handheld\" body2=\"hand_target\" solref=\""
    << num(cfg.grip_time_constant) << " 1\"/></equality>\n"
    << "<actuator>\n"
    << ee.actuators << "</actuator>\n</mujoco>\n";
  return s.str();
}

HandheldSimulator::HandheldSimulator(const HandheldConfig& cfg)
    : cfg_(cfg), detector_(Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitX(), 1.0, 1.0) {
  if (!(cfg.grip_time_constant > 0))
    throw std::runtime_error("sim_mujoco handheld: grip_time_constant must be > 0");
  Rng rng(Rng::derive_seed(cfg.seed, "sim.layout"));
  layout_ = sample_layout(cfg.scene, rng);
  // The device starts where the aerial vehicle's EE starts for this seed
  // (whole-body FK of the sampled base pose and arm joints).
  ee0_ = arm::whole_body_fk(arm::default_arm(), layout_.base_position, layout_.base_eta,
                            layout_.q_arm.data());
  const std::string xml = build_handheld_xml(cfg, layout_, ee0_);
  m_ = compile_mjcf(xml, "the handheld scene assembled for world '" + cfg.scene.world + "'");
  {
    Rng light_rng(Rng::derive_seed(cfg.seed, "sim.lighting"));
    randomize_lighting(m_.get(), cfg.scene.lighting, light_rng);
  }
  d_.reset(mj_makeData(m_.get()));
  detector_ =
      task::InsertionDetector(layout_.hole_center, layout_.hole_axis,
                              0.5 * cfg.scene.task.hole_diameter, cfg.scene.task.success_depth);
  const mjModel* m = m_.get();
  body_ = require_id(m, mjOBJ_BODY, "handheld");
  mocap_ = m->body_mocapid[require_id(m, mjOBJ_BODY, "hand_target")];
  ee_site_ = require_id(m, mjOBJ_SITE, names::kEeSite);
  tip_site_ = require_id(m, mjOBJ_SITE, names::kStickTipSite);
  finger_act_ = require_id(m, mjOBJ_ACTUATOR, "finger_left_servo");
  finger_qpos_ = m->jnt_qposadr[require_id(m, mjOBJ_JOINT, names::kFingerLeft)];
  dt_ns_ = static_cast<std::int64_t>(std::llround(m->opt.timestep * 1e9));
  if (cfg.enable_camera) camera_ = std::make_unique<CameraRenderer>(m, names::kCamera, cfg.camera);
  reset();
}

HandheldSimulator::~HandheldSimulator() = default;

void HandheldSimulator::reset() {
  mjModel* m = m_.get();
  mjData* d = d_.get();
  mj_resetData(m, d);
  // The hand carries the device: every body of its subtree gets the force
  // cancelling its weight, at its centre of mass (where xfrc_applied acts).
  for (int b = body_; b < m->nbody; ++b) {
    int r = b;
    while (r > 0 && r != body_) r = m->body_parentid[r];
    if (r != body_) continue;
    for (int i = 0; i < 3; ++i) d->xfrc_applied[6 * b + i] = -m->body_mass[b] * m->opt.gravity[i];
  }
  target_ = ee0_;
  width_cmd_ = cfg_.scene.task.stick_diameter;  // closed on the stick
  time_ns_ = 0;
  k_camera_ = k_pose_ = 0;
  mj_forward(m, d);
}

void HandheldSimulator::set_target(const Eigen::Isometry3d& world_T_ee, double gripper_width) {
  target_ = world_T_ee;
  width_cmd_ = gripper_width;
}

Eigen::Isometry3d HandheldSimulator::ee_pose() const {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() =
      Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(d_->site_xmat + 9 * ee_site_);
  T.translation() = Eigen::Map<const Eigen::Vector3d>(d_->site_xpos + 3 * ee_site_);
  return T;
}

Eigen::Vector3d HandheldSimulator::stick_tip() const {
  return Eigen::Map<const Eigen::Vector3d>(d_->site_xpos + 3 * tip_site_);
}

double HandheldSimulator::gripper_width() const {
  // Each finger's slide travel opens the grip by that much beyond the stick.
  return cfg_.scene.task.stick_diameter + d_->qpos[finger_qpos_] + d_->qpos[finger_qpos_ + 1];
}

void HandheldSimulator::sample_sensors() {
  const Time t = time();
  auto due = [&](std::int64_t& k, double rate) {
    if (rate <= 0 || t.ns < activation_time(k, rate).ns) return false;
    ++k;
    return true;
  };
  if (due(k_pose_, cfg_.pose_rate)) {
    const Eigen::Isometry3d T = ee_pose();
    out_.ee_pose.stamp = t;
    out_.ee_pose.position = T.translation();
    out_.ee_pose.orientation = Eigen::Quaterniond(T.linear());
    out_.gripper_width = gripper_width();
    out_.pose_new = true;
  }
  if (camera_ && due(k_camera_, cfg_.camera.rate)) {
    camera_->render(d_.get(), t, out_.camera);
    out_.camera_new = true;
  }
}

const HandheldOutputs& HandheldSimulator::step() {
  mjModel* m = m_.get();
  mjData* d = d_.get();
  out_.camera_new = out_.pose_new = false;
  mj_step1(m, d);
  sample_sensors();
  detector_.update(stick_tip());
  const Eigen::Quaterniond q(target_.linear());
  for (int i = 0; i < 3; ++i) d->mocap_pos[3 * mocap_ + i] = target_.translation()(i);
  d->mocap_quat[4 * mocap_ + 0] = q.w();
  d->mocap_quat[4 * mocap_ + 1] = q.x();
  d->mocap_quat[4 * mocap_ + 2] = q.y();
  d->mocap_quat[4 * mocap_ + 3] = q.z();
  const double finger =
      std::clamp(0.5 * (width_cmd_ - cfg_.scene.task.stick_diameter), 0.0, kFingerTravel);
  d->ctrl[finger_act_] = finger;
  d->ctrl[finger_act_ + 1] = finger;
  mj_step2(m, d);
  time_ns_ += dt_ns_;
  return out_;
}

}  // namespace amflow::sim
