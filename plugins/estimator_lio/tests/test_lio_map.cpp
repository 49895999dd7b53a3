// The LIO's map saved through the real loader and engine:
// pipelines/lio_outdoor_map.yaml for a few seconds of the outdoor field, its
// PCD read back with PCL and checked against the field and against what the
// node published.
#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "amflow/cloud/cloud_io.hpp"
#include "test_support.hpp"

using namespace amflow;
namespace fs = std::filesystem;

TEST(LioMap, TheOutdoorMapIsSavedAsAPcdOfTheField) {
  const fs::path out = test::temp_dir("map") / "maps" / "outdoor.pcd";  // maps/ made by the node
  LoadOptions o;
  o.sets = {"clock.duration=6.0", "vars.map_file=" + out.string(),
            "nodes.lio.params.map_period=0.5"};
  auto l = test::load_file(fs::path(AMFLOW_SOURCE_DIR) / "pipelines" / "lio_outdoor_map.yaml", o);
  const RunResult r = l->run();
  ASSERT_EQ(r.status, RunStatus::kCompleted) << r.message;
  const auto& m = r.metrics;
  ASSERT_TRUE(fs::exists(out));
  // The last map published is the one in the file, whole.
  const double published = m.at("lio.map_points_published");
  EXPECT_EQ(m.at("map.points"), published);
  EXPECT_GE(m.at("map.saves"), 1.0);
  EXPECT_EQ(m.count("map.failed"), 0u);
  const cloud::Cloud c = cloud::read_cloud(out);
  ASSERT_EQ(static_cast<double>(c.points.size()), published);
  EXPECT_GT(c.points.size(), 2000u);
  EXPECT_TRUE(c.intensity.empty());
  // In the world frame of the field: the 80 m x 80 m ground plane (z = 0)
  // and what stands on it (the tallest crown reaches 7 m); most returns are
  // ground near the vehicle's start at (0.1, 0, 1.45). Below the ground by at
  // most 10 cm and 1.5 % of the distance (an attitude error of 0.5 deg shows
  // as 35 cm at 40 m).
  std::size_t ground = 0;
  for (const auto& p : c.points) {
    ASSERT_TRUE(p.allFinite());
    ASSERT_LE(p.head<2>().cwiseAbs().maxCoeff(), 40.5f) << p.transpose();
    ASSERT_GT(p.z(), -0.1f - 0.015f * p.head<2>().norm()) << p.transpose();
    ASSERT_LT(p.z(), 7.5f) << p.transpose();
    if (std::abs(p.z()) < 0.1f) ++ground;
  }
  EXPECT_GT(ground, c.points.size() / 4);
  // The header says what PCL users expect of a map.
  std::ifstream f(out, std::ios::binary);
  std::string text((std::istreambuf_iterator<char>(f)), {});
  EXPECT_NE(text.find("FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\n"), std::string::npos);
  EXPECT_NE(text.find("DATA binary\n"), std::string::npos);
  EXPECT_NE(text.find("POINTS " + std::to_string(c.points.size()) + "\n"), std::string::npos);
}
