// Real data: two consecutive outdoor scans of a spinning LiDAR with a
// reference alignment (see /work/shared/data/lidar_scan_pair/README.md).
// The LIO's own map and IEKF update register one to the other from identity.
// The scans are binary PLY (x y z scalar_intensity), read through PCL.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "amflow/cloud/cloud_io.hpp"
#include "amflow/lio/registration.hpp"
#include "amflow/lio/voxel_filter.hpp"
#include "amflow/math/rotation.hpp"

using namespace amflow::lio;
namespace fs = std::filesystem;

namespace {
fs::path data_dir() {
  std::vector<fs::path> c;
  if (const char* e = std::getenv("AMFLOW_DATA_DIR")) c.emplace_back(e);
  c.emplace_back(fs::path(AMFLOW_SOURCE_DIR) / ".." / "shared" / "data");
  c.emplace_back("/work/shared/data");
  for (const auto& d : c)
    if (fs::exists(d / "lidar_scan_pair" / "target.ply")) return d / "lidar_scan_pair";
  return {};
}
}  // namespace

TEST(RealScans, RegistersTheSourceScanToTheTargetMapFromIdentity) {
  const fs::path d = data_dir();
  if (d.empty())
    GTEST_SKIP() << "lidar_scan_pair not found (set AMFLOW_DATA_DIR, or place shared/data beside "
                    "the source tree, or /work/shared/data)";
  const amflow::cloud::Cloud tc = amflow::cloud::read_cloud(d / "target.ply");
  const amflow::cloud::Cloud sc = amflow::cloud::read_cloud(d / "source.ply");
  const auto &target = tc.points, &source = sc.points;
  ASSERT_EQ(target.size(), 69088u);
  ASSERT_EQ(source.size(), 69792u);
  // scalar_intensity read as the intensity, one per point.
  ASSERT_EQ(tc.intensity.size(), target.size());
  ASSERT_EQ(sc.intensity.size(), source.size());
  Eigen::Matrix4d T_ref;
  std::ifstream tf(d / "T_target_source.txt");
  for (int i = 0; i < 16; ++i) tf >> T_ref(i / 4, i % 4);
  ASSERT_TRUE(tf) << "T_target_source.txt unreadable";

  // The production map settings, the scan downsampled as the filter does.
  VoxelMapOptions mo;
  VoxelMap map(mo);
  map.add(target);
  VoxelFilter f(0.5, source.size());
  std::vector<Eigen::Vector3f> scan;
  f.filter(source, scan);
  MatchOptions o;
  o.max_iterations = 30;
  const RegistrationResult r = register_scan(map, scan, Eigen::Isometry3d::Identity(), o);
  const Eigen::Matrix3d R_ref = T_ref.topLeftCorner<3, 3>();
  const Eigen::Vector3d t_ref = T_ref.topRightCorner<3, 1>();
  const double dp = (r.map_T_scan.translation() - t_ref).norm();
  const double dr =
      amflow::math::so3_log(R_ref.transpose() * r.map_T_scan.linear()).norm() * 180 / M_PI;
  std::cout << "real scans: " << r.summary.iterations << " iterations, " << r.summary.matched
            << " matched, error " << dp * 100 << " cm, " << dr << " deg\n";
  EXPECT_LT(dp, 0.05);
  EXPECT_LT(dr, 0.5);
}
