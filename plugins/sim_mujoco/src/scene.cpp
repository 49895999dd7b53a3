#include "amflow/sim/scene.hpp"

#include "amflow/sim/mujoco_errors.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "amflow/arm/arm_description.hpp"

#ifndef AMFLOW_SIM_MODELS_DIR
#define AMFLOW_SIM_MODELS_DIR "models"
#endif

#include "mjcf_text.hpp"

namespace amflow::sim {
namespace {

constexpr const char* kPlatformFile = "hexarotor.xml";
constexpr const char* kTaskFile = "task_peg_in_hole.xml";

using mjcf::num;
using mjcf::vec;

// (default_models_dir() is declared in scene.hpp.)
std::string models_dir(const SceneConfig& cfg) {
  return cfg.models_dir.empty() ? default_models_dir() : cfg.models_dir;
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("sim_mujoco: cannot open model file '" + path + "'");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The children of the <mujoco> root of an MJCF document, as text.
std::string mujoco_inner(const std::string& text, const std::string& path) {
  const auto open = text.find("<mujoco");
  const auto open_end = open == std::string::npos ? open : text.find('>', open);
  const auto close = text.rfind("</mujoco>");
  if (open_end == std::string::npos || close == std::string::npos || close < open_end)
    throw std::runtime_error("sim_mujoco: model file '" + path +
                             "' is not an MJCF document (no <mujoco> ... </mujoco> root)");
  return text.substr(open_end + 1, close - open_end - 1);
}

void replace_marker(std::string& text, const std::string& marker, const std::string& by,
                    const std::string& path) {
  const auto at = text.find(marker);
  if (at == std::string::npos)
    throw std::runtime_error("sim_mujoco: model file '" + path + "' lacks the marker " + marker);
  text.replace(at, marker.size(), by);
}

std::string rotor_sites(const HexarotorParams& p) {
  std::ostringstream s;
  const auto rotors = hexarotor_rotors(p);
  for (std::size_t i = 0; i < rotors.size(); ++i) {
    const Rotor& r = rotors[i];
    const Eigen::Vector3d& c = r.position;
    const Eigen::Vector3d& n = r.axis;
    // The site's z axis is the thrust axis; arms and motors are visuals.
    s << "<site name=\"rotor" << i << "\" pos=\"" << num(c.x()) << " " << num(c.y()) << " "
      << num(c.z()) << "\" zaxis=\"" << num(n.x()) << " " << num(n.y()) << " " << num(n.z())
      << "\" size=\"0.01\"/>\n";
    s << "<geom name=\"arm" << i << "\" class=\"vehicle_visual\" type=\"capsule\" fromto=\"0 0 0 "
      << num(c.x()) << " " << num(c.y())
      << " 0\" size=\"0.012\" material=\"carbon\" mass=\"0\"/>\n";
    s << "<geom name=\"motor" << i
      << "\" class=\"vehicle_visual\" type=\"cylinder\" size=\"0.02 0.015\" pos=\"" << num(c.x())
      << " " << num(c.y()) << " " << num(c.z() - 0.015) << "\" zaxis=\"" << num(n.x()) << " "
      << num(n.y()) << " " << num(n.z()) << "\" material=\"motor\" mass=\"0\"/>\n";
    // Propeller disc (10 inch): visual only, it must not touch the world.
    s << "<geom name=\"prop" << i << "\" type=\"cylinder\" size=\"0.127 0.002\" pos=\""
      << num(c.x() + 0.01 * n.x()) << " " << num(c.y() + 0.01 * n.y()) << " "
      << num(c.z() + 0.01 * n.z()) << "\" zaxis=\"" << num(n.x()) << " " << num(n.y()) << " "
      << num(n.z()) << "\" material=\"" << (r.spin > 0 ? "prop_ccw" : "prop_cw")
      << "\" contype=\"0\" conaffinity=\"0\" mass=\"0\"/>\n";
  }
  return s.str();
}

std::string wall_body(const TaskGeometry& t, const SceneLayout& layout,
                      const std::string& observed) {
  const Eigen::Vector3d& h = layout.hole_center;
  const double th = 0.5 * t.wall_thickness;
  const double a = 0.05;  // half side of the square opening the ring fills
  const double r_in = 0.5 * t.hole_diameter;
  const double r_out = 0.08;  // > a * sqrt(2): the ring covers the opening's corners
  const int n_seg = 16;
  // Tangential half width: covers the outer edge of each sector, with overlap.
  const double w = 1.05 * r_out * std::tan(M_PI / n_seg);
  const double y_lo = -0.5 * t.wall_width - h.y(), y_hi = 0.5 * t.wall_width - h.y();
  const double z_lo = -h.z(), z_hi = t.wall_height - h.z();
  std::ostringstream s;
  // Painted wood: friction 0.4 against the wooden stick; 5 ms contact time
  // constant (stiffer than MuJoCo's 20 ms default) so the rim does not give.
  const std::string common =
      "condim=\"3\" friction=\"0.4 0.005 0.0001\" solref=\"0.005 1\" group=\"0\" contype=\"1\" "
      "conaffinity=\"1\"";
  auto box = [&](const std::string& name, double y0, double y1, double z0, double z1,
                 const char* mat) {
    s << "<geom name=\"" << name << "\" type=\"box\" pos=\"" << num(th) << " "
      << num(0.5 * (y0 + y1)) << " " << num(0.5 * (z0 + z1)) << "\" size=\"" << num(th) << " "
      << num(0.5 * (y1 - y0)) << " " << num(0.5 * (z1 - z0)) << "\" material=\"" << mat << "\" "
      << common << "/>\n";
  };
  s << "<body name=\"task_wall\" pos=\"" << num(h.x()) << " " << num(h.y()) << " " << num(h.z())
    << "\">\n";
  box("wall_left", a, y_hi, z_lo, z_hi, "task_wall");
  box("wall_right", y_lo, -a, z_lo, z_hi, "task_wall");
  box("wall_top", -a, a, a, z_hi, "task_wall");
  box("wall_bottom", -a, a, z_lo, -a, "task_wall");
  // The rim is its own (small) static body: the broadphase only pairs it
  // with the stick when the stick is near the hole.
  s << "<body name=\"task_hole\">\n";
  for (int k = 0; k < n_seg; ++k) {
    const double th_k = 2.0 * M_PI * k / n_seg;
    const double rc = 0.5 * (r_in + r_out);
    s << "<geom name=\"hole_rim" << k << "\" type=\"box\" pos=\"" << num(th) << " "
      << num(rc * std::cos(th_k)) << " " << num(rc * std::sin(th_k)) << "\" quat=\""
      << num(std::cos(0.5 * th_k)) << " " << num(std::sin(0.5 * th_k)) << " 0 0\" size=\""
      << num(th) << " " << num(0.5 * (r_out - r_in)) << " " << num(w) << "\" material=\"task_rim\" "
      << common << "/>\n";
  }
  s << "<site name=\"hole_center\" pos=\"0 0 0\" size=\"0.005\" group=\"0\"/>\n";
  s << "</body>\n";
  // The episode video's observer: 2.2 m to the side of the approach, 1.4 m
  // back from the wall and 0.5 m above the hole, turned towards the vehicle
  // wherever it flies (the wall, the arm and the stick in one view).
  s << "<camera name=\"" << names::kSceneCamera
    << "\" mode=\"targetbody\" target=\"" << observed
    << "\" pos=\"-1.4 -2.2 0.5\" fovy=\"50\"/>\n";
  s << "</body>\n";
  return s.str();
}

}  // namespace

std::string default_models_dir() {
  // 1. An explicit override; 2. the source tree this was built from; 3. the
  // installed data folder; 4. AMFLOW_DATA_PATH entries (as the engine's
  // resolve_path searches them). Falls back to the source tree, which the
  // "missing file" error then names.
  namespace fs = std::filesystem;
  if (const char* env = std::getenv("AMFLOW_SIM_MODELS_DIR"); env && *env) return env;
  if (fs::exists(fs::path(AMFLOW_SIM_MODELS_DIR) / kPlatformFile)) return AMFLOW_SIM_MODELS_DIR;
#ifdef AMFLOW_SIM_INSTALLED_MODELS_DIR
  if (fs::exists(fs::path(AMFLOW_SIM_INSTALLED_MODELS_DIR) / kPlatformFile))
    return AMFLOW_SIM_INSTALLED_MODELS_DIR;
#endif
  if (const char* dp = std::getenv("AMFLOW_DATA_PATH"); dp && *dp) {
    std::string paths = dp;
    std::size_t start = 0;
    while (start <= paths.size()) {
      const std::size_t end = std::min(paths.find(':', start), paths.size());
      const fs::path cand = fs::path(paths.substr(start, end - start)) / "sim_mujoco" / "models";
      if (fs::exists(cand / kPlatformFile)) return cand.string();
      start = end + 1;
    }
  }
  return AMFLOW_SIM_MODELS_DIR;
}

Eigen::Vector3d balanced_base_com(const HexarotorParams& p, double ee_mass) {
  const arm::ArmDescription& arm = arm::default_arm();
  Eigen::Isometry3d T = arm::offset_transform(arm.mount_xyz, arm.mount_rpy);
  Eigen::Vector3d moment = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < arm.joints.size(); ++i) {
    const arm::Joint& j = arm.joints[i];
    T = T * arm::offset_transform(j.origin_xyz, j.origin_rpy);
    T.rotate(Eigen::AngleAxisd(arm.q_nominal[i], j.axis));
    moment += j.link_mass * (T * j.link_com);
  }
  const Eigen::Isometry3d ee = arm::forward_kinematics(arm, arm.q_nominal.data());
  moment += ee_mass * ee.translation();
  return {-moment.x() / p.base_mass, -moment.y() / p.base_mass, 0.0};
}

const std::vector<std::string>& world_names() {
  static const std::vector<std::string> n{"indoor", "outdoor_field"};
  return n;
}

SceneLayout sample_layout(const SceneConfig& cfg, Rng& rng) {
  const arm::ArmDescription& arm = arm::default_arm();
  SceneLayout l;
  l.hole_center = {cfg.task.wall_x, 0.0, cfg.task.hole_height};
  l.hole_axis = Eigen::Vector3d::UnitX();
  l.base_position = {0.1, 0.0, 1.45};
  l.base_eta = Eigen::Vector3d::Zero();
  l.q_arm = arm.q_nominal;
  if (!cfg.randomize) return l;
  const RandomizationRanges& r = cfg.ranges;
  // Fixed draw order: the layout of a seed does not depend on anything else.
  l.hole_center.y() += rng.uniform(-r.hole_dy, r.hole_dy);
  l.hole_center.z() += rng.uniform(-r.hole_dz, r.hole_dz);
  l.base_position = {rng.uniform(r.base_x_min, r.base_x_max), rng.uniform(-r.base_dy, r.base_dy),
                     rng.uniform(r.base_z_min, r.base_z_max)};
  l.base_eta = {0.0, 0.0, rng.uniform(-r.base_dyaw, r.base_dyaw)};
  for (std::size_t i = 0; i < l.q_arm.size(); ++i) {
    const arm::Joint& j = arm.joints[i];
    l.q_arm[i] = std::clamp(l.q_arm[i] + rng.uniform(-r.dq, r.dq), j.lower, j.upper);
  }
  return l;
}

void randomize_lighting(mjModel* m, const LightingRanges& r, Rng& rng) {
  if (!r.enabled || m == nullptr) return;
  constexpr double kDeg = 3.14159265358979323846 / 180.0;
  const double gain = rng.uniform(r.intensity_min, r.intensity_max);
  const double t = rng.uniform(-r.tint, r.tint);
  const double tint[3] = {1.0 + t, 1.0, 1.0 - t};
  auto scale = [&](float* rgb, double k) {
    for (int c = 0; c < 3; ++c)
      rgb[c] = static_cast<float>(std::clamp(rgb[c] * k * gain * tint[c], 0.0, 1.0));
  };
  // The draws are made in a fixed order whatever the world, so a seed's
  // lighting depends only on the seed and the world's number of lights.
  const int key = m->nlight > 0 ? static_cast<int>(rng.uniform_int(0, m->nlight - 1)) : -1;
  const double azimuth = rng.uniform(0.0, 360.0) * kDeg;
  const double elevation = rng.uniform(r.key_elevation_min_deg, r.key_elevation_max_deg) * kDeg;
  const double key_gain = rng.uniform(1.0, r.key_gain_max);
  const double ambient = rng.uniform(0.0, r.ambient_max);
  for (int i = 0; i < m->nlight; ++i) {
    const double other_gain = rng.uniform(r.other_gain_min, 1.0);
    if (i == key) {
      // The light shines *towards* dir: down from the drawn elevation.
      m->light_dir[3 * i + 0] = static_cast<mjtNum>(-std::cos(elevation) * std::cos(azimuth));
      m->light_dir[3 * i + 1] = static_cast<mjtNum>(-std::cos(elevation) * std::sin(azimuth));
      m->light_dir[3 * i + 2] = static_cast<mjtNum>(-std::sin(elevation));
      for (int c = 0; c < 3; ++c) m->light_dir0[3 * i + c] = m->light_dir[3 * i + c];
      scale(m->light_diffuse + 3 * i, key_gain);
      for (int c = 0; c < 3; ++c) m->light_ambient[3 * i + c] = static_cast<float>(ambient);
    } else {
      scale(m->light_diffuse + 3 * i, other_gain);
    }
  }
  scale(m->vis.headlight.diffuse, rng.uniform(r.other_gain_min, 1.0));
}

std::string world_mjcf(const SceneConfig& cfg) {
  const auto& worlds = world_names();
  if (std::find(worlds.begin(), worlds.end(), cfg.world) == worlds.end()) {
    std::string valid;
    for (const auto& w : worlds) valid += (valid.empty() ? "" : ", ") + w;
    throw std::runtime_error("sim_mujoco: unknown world '" + cfg.world +
                             "' (valid worlds: " + valid + ")");
  }
  const std::string world_path =
      (std::filesystem::path(models_dir(cfg)) / (cfg.world + ".xml")).string();
  return mujoco_inner(read_file(world_path), world_path);
}

std::string task_mjcf(const SceneConfig& cfg, const SceneLayout& layout,
                      const std::string& observed) {
  const std::string task_path = (std::filesystem::path(models_dir(cfg)) / kTaskFile).string();
  std::string task = mujoco_inner(read_file(task_path), task_path);
  replace_marker(task, "<!--AMFLOW:WALL-->", wall_body(cfg.task, layout, observed), task_path);
  return task;
}

std::string scene_header_mjcf(const SceneConfig& cfg) {
  std::ostringstream s;
  // Radians everywhere (joint ranges come from the arm description).
  s << "<compiler angle=\"radian\" inertiafromgeom=\"auto\"/>\n"
    // Euler integration at 1 ms: joint damping is integrated implicitly, and
    // 1 ms resolves the 5 ms contacts and the 30 ms motor lag.
    << "<option timestep=\"" << num(cfg.timestep)
    << "\" gravity=\"0 0 -9.81\" integrator=\"Euler\" density=\"0\" viscosity=\"0\"/>\n"
    << "<visual><quality shadowsize=\"0\" offsamples=\"0\"/>"
    << "<global offwidth=\"256\" offheight=\"256\"/></visual>\n";
  return s.str();
}

std::string build_scene_xml(const SceneConfig& cfg, const SceneLayout& layout) {
  const std::string world = world_mjcf(cfg);
  const std::filesystem::path dir(models_dir(cfg));
  const std::string platform_path = (dir / kPlatformFile).string();
  std::string platform = mujoco_inner(read_file(platform_path), platform_path);
  const std::string task = task_mjcf(cfg, layout, names::kBase);

  const HexarotorParams& hp = cfg.hexarotor;
  const ArmMjcf arm = arm_mjcf(cfg.task);
  replace_marker(platform, "<!--AMFLOW:BASE_INERTIAL-->",
                 "<inertial pos=\"" + vec(balanced_base_com(hp, kEeExtraMass)) + "\" mass=\"" +
                     num(hp.base_mass) + "\" diaginertia=\"" + num(hp.base_inertia.x()) + " " +
                     num(hp.base_inertia.y()) + " " + num(hp.base_inertia.z()) + "\"/>",
                 platform_path);
  replace_marker(platform, "<!--AMFLOW:ROTORS-->", rotor_sites(hp), platform_path);
  replace_marker(platform, "<!--AMFLOW:ARM-->", arm.bodies, platform_path);

  std::ostringstream s;
  s << "<mujoco model=\"amflow_" << cfg.world << "\">\n"
    << scene_header_mjcf(cfg) << world << platform << task << "<actuator>\n"
    << arm.actuators << "</actuator>\n</mujoco>\n";
  return s.str();
}

ModelPtr compile_mjcf(const std::string& xml, const std::string& origin) {
  // mjVFS holds 2000 file names of 1000 bytes: ~2 MB, so it lives on the heap.
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  const char* name = "amflow_scene.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), name, static_cast<int>(xml.size())) != 0)
    throw std::runtime_error("sim_mujoco: cannot allocate the MuJoCo VFS for " + origin);
  const int idx = mj_findFileVFS(vfs.get(), name);
  std::memcpy(vfs->filedata[idx], xml.data(), xml.size());
  char err[1024] = {0};
  mjModel* m = mj_loadXML(name, vfs.get(), err, sizeof(err));
  mj_deleteVFS(vfs.get());
  if (!m) throw std::runtime_error("sim_mujoco: MuJoCo rejected " + origin + ": " + err);
  return ModelPtr(m);
}

ModelPtr load_mjcf_file(const std::string& path) {
  if (!std::filesystem::exists(path))
    throw std::runtime_error("sim_mujoco: model file '" + path + "' does not exist");
  char err[1024] = {0};
  mjModel* m = mj_loadXML(path.c_str(), nullptr, err, sizeof(err));
  if (!m) throw std::runtime_error("sim_mujoco: MuJoCo rejected '" + path + "': " + err);
  return ModelPtr(m);
}

ModelPtr build_scene_model(const SceneConfig& cfg, const SceneLayout& layout) {
  throw_on_mujoco_errors();  // a fatal MuJoCo error is an exception, not exit(1)
  const std::string xml = build_scene_xml(cfg, layout);
  try {
    return compile_mjcf(xml, "the scene assembled for world '" + cfg.world + "'");
  } catch (const std::runtime_error& assembled) {
    const std::filesystem::path dir(models_dir(cfg));
    for (const std::string& f :
         {cfg.world + ".xml", std::string(kPlatformFile), std::string(kTaskFile)})
      load_mjcf_file((dir / f).string());  // throws naming the file
    throw;
  }
}

}  // namespace amflow::sim
