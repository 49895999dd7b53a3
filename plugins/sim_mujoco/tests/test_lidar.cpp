// LiDAR returns lie on known geometry within the range noise.
#include <gtest/gtest.h>

#include <cmath>

#include "amflow/sim/lidar.hpp"
#include "amflow/sim/scene.hpp"
#include "amflow/sim/simulator.hpp"

using namespace amflow;
using namespace amflow::sim;

TEST(SimLidar, FloorReturnsMatchTheAnalyticRangeWithinNoise) {
  // Sensor upside down 2 m above an infinite floor: a ray of sensor
  // elevation el hits it at r = 2 / sin(el) (if within 40 m).
  const double h = 2.0;
  ModelPtr m = compile_mjcf(
      "<mujoco><worldbody><geom name=\"floor\" type=\"plane\" size=\"100 100 0.1\"/>"
      "<site name=\"lidar\" pos=\"0 0 2\" quat=\"0 1 0 0\"/></worldbody></mujoco>",
      "lidar test model");
  DataPtr d(mj_makeData(m.get()));
  mj_forward(m.get(), d.get());
  LidarParams p;
  Lidar lidar(m.get(), mj_name2id(m.get(), mjOBJ_SITE, "lidar"), p, 42);
  msgs::PointCloud pc;
  lidar.scan_now(d.get(), Time{}, pc);
  int expected = 0;
  for (int k = 0; k < p.points_per_scan; ++k) {
    const Eigen::Vector3d dir = lidar.direction(0, k, nullptr);
    if (dir.z() > 0 && h / dir.z() <= p.range_max) ++expected;
  }
  ASSERT_GT(expected, 10000);
  // Dropouts: binomial, 4 sigma.
  const double keep = 1 - p.dropout;
  EXPECT_NEAR(pc.points.size(), keep * expected, 4 * std::sqrt(expected * p.dropout * keep));
  double sum = 0, sum2 = 0;
  for (const auto& pt : pc.points) {
    const double r = std::sqrt(double(pt.x) * pt.x + double(pt.y) * pt.y + double(pt.z) * pt.z);
    ASSERT_GT(pt.z, 0.0f);
    const double r_true = h * r / pt.z;
    sum += r - r_true;
    sum2 += (r - r_true) * (r - r_true);
    EXPECT_GE(pt.time_offset, 0.0f);
    EXPECT_LT(pt.time_offset, 0.1f);
  }
  const double n = static_cast<double>(pc.points.size());
  const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 0.0, 4 * p.range_std / std::sqrt(n));
  EXPECT_NEAR(sd, p.range_std, 0.05 * p.range_std);
}

TEST(SimLidar, PatternIsNonRepetitiveAcrossScans) {
  ModelPtr m = compile_mjcf("<mujoco><worldbody><site name=\"s\"/></worldbody></mujoco>", "t");
  Lidar lidar(m.get(), 0, LidarParams{}, 1);
  double diff = 0;
  for (int k = 0; k < 1000; ++k)
    diff += (lidar.direction(0, k, nullptr) - lidar.direction(1, k, nullptr)).norm();
  EXPECT_GT(diff / 1000, 0.05);
}

TEST(SimLidar, IndoorScanSeesTheRoomAndWallButNotTheVehicle) {
  SimConfig c;
  c.seed = 4;
  c.sensors.enable_camera = false;
  Simulator sim(c);
  bool got = false;
  for (int i = 0; i < 200 && !got; ++i) got = sim.step().lidar_new;
  ASSERT_TRUE(got);
  const auto& pc = sim.lidar_scan();
  ASSERT_GT(pc.points.size(), 15000u);
  // The vehicle barely moves in 0.1 s of hover: use the sensor pose now.
  const mjModel* m = sim.model();
  const int s = mj_name2id(m, mjOBJ_SITE, names::kLidarSite);
  const Eigen::Vector3d o = Eigen::Map<const Eigen::Vector3d>(sim.data()->site_xpos + 3 * s);
  const Eigen::Matrix3d R =
      Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(sim.data()->site_xmat + 9 * s);
  const double wall_x = sim.layout().hole_center.x();
  int floor = 0, wall = 0;
  for (const auto& pt : pc.points) {
    const Eigen::Vector3d ps(pt.x, pt.y, pt.z);
    EXPECT_GT(ps.norm(), 0.3);  // nothing of the vehicle itself
    const Eigen::Vector3d w = o + R * ps;
    // Inside the 10 x 10 x 3.5 m room (plus noise).
    EXPECT_LE(std::abs(w.x()), 5.1);
    EXPECT_LE(std::abs(w.y()), 5.1);
    EXPECT_GE(w.z(), -0.1);
    if (std::abs(w.z()) < 0.1) ++floor;
    if (std::abs(w.x() - wall_x) < 0.1 && std::abs(w.y()) < 1.5 && w.z() > 0.1) ++wall;
  }
  EXPECT_GT(floor, 2000);
  EXPECT_GT(wall, 500);
}

TEST(SimLidar, BinnedRaysAgreeWithMjRay) {
  // Reference: MuJoCo's own mj_ray with the same group filter, every ray.
  for (const char* world : {"indoor", "outdoor_field"}) {
    SimConfig c;
    c.seed = 8;
    c.scene.world = world;
    c.sensors.enable_camera = false;
    Simulator sim(c);
    sim.run_for(0.05);
    const mjModel* m = sim.model();
    const mjData* d = sim.data();
    Lidar* lidar = sim.lidar();
    lidar->prepare(d);
    const int s = mj_name2id(m, mjOBJ_SITE, names::kLidarSite);
    const mjtNum* o = d->site_xpos + 3 * s;
    const Eigen::Matrix3d R =
        Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(d->site_xmat + 9 * s);
    mjtByte groups[mjNGROUP] = {1, 1, 1, 1, 1, 1};
    groups[kVehicleGeomGroup] = 0;
    int hits = 0;
    for (int k = 0; k < lidar->params().points_per_scan; ++k) {
      double az = 0;
      const Eigen::Vector3d v = R * lidar->direction(3, k, nullptr, &az);
      int g_ref = -1, g = -1;
      const double ref = mj_ray(m, d, o, v.data(), groups, 1, -1, &g_ref);
      const double got = lidar->ray(d, o, v.data(), az, &g);
      ASSERT_NEAR(got, ref, 1e-9) << world << " ray " << k;
      ASSERT_EQ(g, g_ref) << world << " ray " << k;
      hits += ref >= 0;
    }
    EXPECT_GT(hits, 5000) << world;
  }
}
