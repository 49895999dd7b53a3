// Scene assembly: the arm is built from default_arm(), the vehicle matches
// the brief's design envelope, and bad inputs give located errors.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>
#include <vector>

#include "amflow/arm/arm_description.hpp"
#include "amflow/math/rotation.hpp"
#include "amflow/sim/simulator.hpp"

using namespace amflow;
using namespace amflow::sim;

namespace {
::testing::AssertionResult matches(const std::string& text, const std::string& re) {
  if (std::regex_search(text, std::regex(re))) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "'" << text << "' does not match /" << re << "/";
}
SimConfig quiet_config(const std::string& world = "indoor") {
  SimConfig c;
  c.scene.world = world;
  c.sensors.enable_camera = false;
  c.sensors.enable_lidar = false;
  return c;
}
}  // namespace

TEST(SimScene, BothWorldsCompileWithTotalMassInRange) {
  for (const auto& w : world_names()) {
    Simulator sim(quiet_config(w));
    EXPECT_GE(sim.total_mass(), 3.0) << w;
    EXPECT_LE(sim.total_mass(), 5.0) << w;
  }
}

TEST(SimScene, ArmKinematicsMatchTheSharedDescription) {
  // Independent reference: amflow::arm::whole_body_fk on the same state.
  Simulator sim(quiet_config());
  const std::vector<double> q{0.3, -0.4, 0.7, -0.2};
  const Eigen::Vector3d p(0.2, -0.1, 1.4), eta(0.05, -0.08, 0.6);
  const Eigen::Quaterniond qb(math::euler_zyx_to_rotation(eta));
  sim.set_kinematic_state(p, qb, q);
  const Eigen::Isometry3d ref = arm::whole_body_fk(arm::default_arm(), p, eta, q.data());
  const Eigen::Isometry3d got = sim.ee_pose();
  EXPECT_LT((got.translation() - ref.translation()).norm(), 1e-9);
  EXPECT_TRUE(got.linear().isApprox(ref.linear(), 1e-9));
  // The stick points along the EE x axis.
  const Eigen::Vector3d tip_in_ee = got.inverse() * sim.stick_tip();
  EXPECT_NEAR(tip_in_ee.x(), SceneConfig{}.task.stick_length, 1e-9);
  EXPECT_NEAR(tip_in_ee.y(), 0.0, 1e-9);
  EXPECT_NEAR(tip_in_ee.z(), 0.0, 1e-9);
}

TEST(SimScene, ArmMassesAndLimitsComeFromTheDescription) {
  Simulator sim(quiet_config());
  const mjModel* m = sim.model();
  for (const auto& j : arm::default_arm().joints) {
    const int jid = mj_name2id(m, mjOBJ_JOINT, j.name.c_str());
    ASSERT_GE(jid, 0) << j.name;
    EXPECT_DOUBLE_EQ(m->jnt_range[2 * jid], j.lower);
    EXPECT_DOUBLE_EQ(m->jnt_range[2 * jid + 1], j.upper);
    EXPECT_DOUBLE_EQ(m->body_mass[m->jnt_bodyid[jid]], j.link_mass);
  }
}

TEST(SimScene, HoleIsWhereTheLayoutSaysAndRandomisedPerSeed) {
  SimConfig a = quiet_config(), b = quiet_config();
  a.seed = 1;
  b.seed = 2;
  Simulator sa(a), sb(b);
  const int site = mj_name2id(sa.model(), mjOBJ_SITE, "hole_center");
  mj_forward(sa.model(), sa.data());
  const Eigen::Vector3d hc = Eigen::Map<const Eigen::Vector3d>(sa.data()->site_xpos + 3 * site);
  EXPECT_LT((hc - sa.layout().hole_center).norm(), 1e-12);
  EXPECT_NEAR(hc.z(), 1.3, 0.1 + 1e-9);
  EXPECT_GT((sa.layout().hole_center - sb.layout().hole_center).norm(), 1e-4);
  EXPECT_GT((sa.layout().base_position - sb.layout().base_position).norm(), 1e-4);
  EXPECT_NE(sa.layout().q_arm, sb.layout().q_arm);
}

TEST(SimScene, UnknownWorldListsTheValidNames) {
  try {
    Simulator sim(quiet_config("moon"));
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    EXPECT_TRUE(matches(std::string(e.what()), "unknown world 'moon'.*indoor, outdoor_field"));
  }
}

TEST(SimScene, MissingModelFileIsNamed) {
  SimConfig c = quiet_config();
  c.scene.models_dir = "/nonexistent/models";
  try {
    Simulator sim(c);
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    EXPECT_TRUE(matches(std::string(e.what()), "/nonexistent/models/indoor.xml"));
  }
}

TEST(SimScene, InvalidWorldFileIsNamedWithMujocosError) {
  const auto dir = std::filesystem::temp_directory_path() / "amflow_sim_bad_models";
  std::filesystem::create_directories(dir);
  const std::filesystem::path src(default_models_dir());
  for (const char* f : {"hexarotor.xml", "task_peg_in_hole.xml"})
    std::filesystem::copy_file(src / f, dir / f, std::filesystem::copy_options::overwrite_existing);
  std::ofstream(dir / "indoor.xml")
      << "<mujoco><worldbody><geom type=\"bogus\"/></worldbody></mujoco>";
  SimConfig c = quiet_config();
  c.scene.models_dir = dir.string();
  try {
    Simulator sim(c);
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    const std::string msg = e.what();
    EXPECT_TRUE(matches(msg, "indoor.xml"));
    EXPECT_TRUE(matches(msg, "bogus"));  // MuJoCo's own text
  }
}

TEST(SimScene, VehicleIsBalancedOverTheRotorCentreAtTheNominalArmPose) {
  // Reference: MuJoCo's own subtree centre of mass (every body and geom mass).
  SimConfig c = quiet_config();
  c.scene.randomize = false;
  Simulator sim(c);
  sim.set_kinematic_state({0, 0, 1.5}, Eigen::Quaterniond::Identity(),
                          arm::default_arm().q_nominal);
  const int base = mj_name2id(sim.model(), mjOBJ_BODY, "base");
  const Eigen::Vector3d com = Eigen::Map<const Eigen::Vector3d>(sim.data()->subtree_com + 3 * base);
  // Within 1 mm: the gripper parts are lumped at the EE for the balance.
  EXPECT_NEAR(com.x(), 0.0, 1e-3);
  EXPECT_NEAR(com.y(), 0.0, 1e-3);
}

TEST(SimScene, LightingRandomisationIsSeededBoundedAndOffByDefault) {
  const SceneConfig base = quiet_config().scene;
  auto lights = [](const mjModel* m) {
    std::vector<double> v;
    for (int i = 0; i < 3 * m->nlight; ++i) {
      v.push_back(m->light_dir[i]);
      v.push_back(m->light_diffuse[i]);
    }
    for (int c = 0; c < 3; ++c) v.push_back(m->vis.headlight.diffuse[c]);
    return v;
  };
  SimConfig off = quiet_config();
  const std::vector<double> nominal = lights(Simulator(off).model());
  off.seed = 99;
  EXPECT_EQ(lights(Simulator(off).model()), nominal);  // off: the world's own lights
  SimConfig on = quiet_config();
  on.scene.lighting.enabled = true;
  on.seed = 5;
  const Simulator a(on), a2(on);
  on.seed = 6;
  const Simulator b(on);
  EXPECT_EQ(lights(a.model()), lights(a2.model()));  // same seed, same lights
  EXPECT_NE(lights(a.model()), lights(b.model()));
  EXPECT_NE(lights(a.model()), nominal);
  // Exactly one light was re-aimed per seed: the key, from above the
  // horizon within the elevation range; every diffuse stays in [0, 1].
  const LightingRanges& r = base.lighting;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    on.seed = seed;
    const Simulator s(on);
    const mjModel* m = s.model();
    int reaimed = 0;
    for (int i = 0; i < m->nlight; ++i) {
      const Eigen::Vector3d d(m->light_dir[3 * i], m->light_dir[3 * i + 1],
                              m->light_dir[3 * i + 2]);
      const Eigen::Vector3d d0(nominal[6 * i], nominal[6 * i + 2], nominal[6 * i + 4]);
      if ((d - d0).norm() > 1e-9) {
        ++reaimed;
        EXPECT_NEAR(d.norm(), 1.0, 1e-9);
        const double elevation = std::asin(-d.z()) * 180.0 / M_PI;
        EXPECT_GE(elevation, r.key_elevation_min_deg - 1e-9);
        EXPECT_LE(elevation, r.key_elevation_max_deg + 1e-9);
      }
      for (int c = 0; c < 3; ++c) {
        EXPECT_GE(m->light_diffuse[3 * i + c], 0.0f);
        EXPECT_LE(m->light_diffuse[3 * i + c], 1.0f);
      }
    }
    EXPECT_EQ(reaimed, 1) << "seed " << seed;
  }
}
