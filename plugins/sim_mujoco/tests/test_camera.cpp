// The egocentric camera renders offscreen (OSMesa) and the image follows the pose.
#include <gtest/gtest.h>

#include <cmath>

#include "amflow/math/rotation.hpp"
#include "amflow/sim/simulator.hpp"

using namespace amflow;
using namespace amflow::sim;

namespace {
double mean_abs_diff(const msgs::Image& a, const msgs::Image& b) {
  double s = 0;
  for (std::size_t i = 0; i < a.data.size(); ++i) s += std::abs(int(a.data[i]) - int(b.data[i]));
  return s / static_cast<double>(a.data.size());
}
double pixel_std(const msgs::Image& a) {
  double m = 0, s = 0;
  for (auto v : a.data) m += v;
  m /= static_cast<double>(a.data.size());
  for (auto v : a.data) s += (v - m) * (v - m);
  return std::sqrt(s / static_cast<double>(a.data.size()));
}
std::unique_ptr<Simulator> make(const std::string& world) {
  SimConfig c;
  c.scene.world = world;
  c.sensors.enable_lidar = false;
  try {
    return std::make_unique<Simulator>(c);
  } catch (const std::runtime_error& e) {
    if (std::string(e.what()).find("GL context") != std::string::npos) return nullptr;
    throw;
  }
}
}  // namespace

TEST(SimCamera, ImageChangesWithThePoseAndIsRepeatable) {
  auto sim = make("indoor");
  if (!sim) GTEST_SKIP() << "no OSMesa GL context can be created on this machine";
  const auto& q = sim->layout().q_arm;
  const Eigen::Vector3d p(0.2, 0.0, 1.5);
  msgs::Image a, a2, b;
  sim->set_kinematic_state(p, Eigen::Quaterniond::Identity(), q);
  sim->camera()->render(sim->data(), Time{}, a);
  sim->camera()->render(sim->data(), Time{}, a2);
  sim->set_kinematic_state(p, Eigen::Quaterniond(Eigen::AngleAxisd(0.6, Eigen::Vector3d::UnitZ())),
                           q);
  sim->camera()->render(sim->data(), Time{}, b);
  ASSERT_EQ(a.width, 96);
  ASSERT_EQ(a.height, 96);
  ASSERT_EQ(a.data.size(), 96u * 96u * 3u);
  EXPECT_GT(pixel_std(a), 5.0);          // a scene, not a blank frame
  EXPECT_EQ(mean_abs_diff(a, a2), 0.0);  // same state, same image
  EXPECT_GT(mean_abs_diff(a, b), 5.0);   // turned 34 deg: a different view
}

TEST(SimCamera, StickAndWallAreInViewFacingTheHole) {
  // Facing the wall, the lower centre of the image shows the stick and the
  // rest mostly the white wall: the two worlds differ in colour elsewhere.
  auto in = make("indoor");
  if (!in) GTEST_SKIP() << "no OSMesa GL context can be created on this machine";
  auto out = make("outdoor_field");
  const Eigen::Vector3d p(0.2, 0.0, 1.5);
  msgs::Image a, b;
  in->set_kinematic_state(p, Eigen::Quaterniond::Identity(), in->layout().q_arm);
  out->set_kinematic_state(p, Eigen::Quaterniond::Identity(), in->layout().q_arm);
  in->camera()->render(in->data(), Time{}, a);
  out->camera()->render(out->data(), Time{}, b);
  EXPECT_GT(mean_abs_diff(a, b), 1.0);
}

TEST(SimCamera, SimulatorPublishesFramesAtTheConfiguredRate) {
  auto sim = make("indoor");
  if (!sim) GTEST_SKIP() << "no OSMesa GL context can be created on this machine";
  int frames = 0;
  for (int i = 0; i < 1000; ++i) frames += sim->step().camera_new ? 1 : 0;
  EXPECT_EQ(frames, 15);  // 15 Hz over 1 s
}

TEST(SimCamera, LightingRandomisationChangesTheImageNotTheScene) {
  auto make_lit = [](bool randomized) -> std::unique_ptr<Simulator> {
    SimConfig c;
    c.seed = 1;
    c.sensors.enable_lidar = false;
    c.scene.lighting.enabled = randomized;
    try {
      return std::make_unique<Simulator>(c);
    } catch (const std::runtime_error& e) {
      if (std::string(e.what()).find("GL context") != std::string::npos) return nullptr;
      throw;
    }
  };
  auto plain = make_lit(false);
  if (!plain) GTEST_SKIP() << "no OSMesa GL context can be created on this machine";
  auto lit = make_lit(true), lit2 = make_lit(true);
  const Eigen::Vector3d p(0.2, 0.0, 1.5);
  const auto& q = plain->layout().q_arm;
  msgs::Image a, b, b2;
  for (auto* s : {plain.get(), lit.get(), lit2.get()})
    s->set_kinematic_state(p, Eigen::Quaterniond::Identity(), q);
  plain->camera()->render(plain->data(), Time{}, a);
  lit->camera()->render(lit->data(), Time{}, b);
  lit2->camera()->render(lit2->data(), Time{}, b2);
  EXPECT_GT(mean_abs_diff(a, b), 2.0);   // another light: another image
  EXPECT_EQ(mean_abs_diff(b, b2), 0.0);  // seeded: the same one again
  EXPECT_GT(pixel_std(b), 5.0);          // still a lit scene, not a blank frame
  // Only the lights changed: the layout (hole, start pose) is the seed's own.
  EXPECT_EQ(lit->layout().hole_center, plain->layout().hole_center);
}
