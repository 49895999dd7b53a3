// The hashed structures: the voxel index against std::map, the voxel filter
// against a brute-force grid, the map's k-NN against brute force, its
// bounded memory (LRU eviction), and the plane fit against a known plane.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <map>
#include <random>
#include <tuple>

#include "amflow/lio/plane_fit.hpp"
#include "amflow/lio/voxel_filter.hpp"
#include "amflow/lio/voxel_map.hpp"

using namespace amflow::lio;

TEST(VoxelIndex, AgreesWithStdMapUnderRandomInsertsAndErases) {
  std::mt19937 rng(4);
  std::uniform_int_distribution<int> c(-20, 20);
  VoxelIndex idx(3000);
  std::map<std::tuple<int, int, int>, int> ref;
  for (int op = 0; op < 20000; ++op) {
    const VoxelKey k{c(rng), c(rng), c(rng) % 3};
    const auto t = std::make_tuple(k.x, k.y, k.z);
    const bool present = ref.count(t) > 0;
    ASSERT_EQ(idx.find(k) != VoxelIndex::kNone, present);
    if (present && (op % 3 == 0)) {
      idx.erase(k);
      ref.erase(t);
    } else if (!present && ref.size() < 3000) {
      idx.insert(k, op);
      ref[t] = op;
    }
  }
  EXPECT_EQ(idx.size(), ref.size());
  for (const auto& [t, v] : ref)
    EXPECT_EQ(idx.find({std::get<0>(t), std::get<1>(t), std::get<2>(t)}), v);
}

TEST(VoxelFilter, KeepsOneCentroidPerOccupiedVoxel) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-3.0f, 3.0f);
  std::vector<Eigen::Vector3f> in(5000), out;
  for (auto& p : in) p = {u(rng), u(rng), u(rng)};
  VoxelFilter f(0.5, in.size());
  f.filter(in, out);
  std::map<std::tuple<int, int, int>, std::pair<Eigen::Vector3f, int>> ref;
  for (const auto& p : in) {
    const VoxelKey k = voxel_of(p, 2.0f);
    auto& e = ref[{k.x, k.y, k.z}];
    if (e.second == 0) e.first.setZero();
    e.first += p;
    ++e.second;
  }
  ASSERT_EQ(out.size(), ref.size());
  for (const auto& p : out) {
    const VoxelKey k = voxel_of(p, 2.0f);
    const auto& e = ref.at({k.x, k.y, k.z});
    EXPECT_LT((p - e.first / static_cast<float>(e.second)).norm(), 1e-5f);
  }
}

TEST(VoxelMap, NearestNeighboursMatchBruteForceWithinHalfAVoxel) {
  std::mt19937 rng(6);
  std::uniform_real_distribution<float> u(-2.0f, 2.0f);
  VoxelMapOptions o;
  o.voxel_size = 0.5;
  o.max_points_per_voxel = 50;
  o.min_point_distance = 0.0;
  VoxelMap map(o);
  std::vector<Eigen::Vector3f> pts(3000);
  for (auto& p : pts) p = {u(rng), u(rng), u(rng)};
  map.add(pts);
  ASSERT_EQ(map.points(), pts.size());
  Neighbours nb;
  for (int q = 0; q < 200; ++q) {
    const Eigen::Vector3f x(u(rng) * 0.8f, u(rng) * 0.8f, u(rng) * 0.8f);
    map.nearest(x, 5, 0.25f, nb);  // within voxel/2 the 2x2x2 search is exact
    std::vector<float> d;
    for (const auto& p : pts)
      if ((p - x).norm() < 0.25f) d.push_back((p - x).squaredNorm());
    std::sort(d.begin(), d.end());
    ASSERT_EQ(nb.count, static_cast<int>(std::min<std::size_t>(5, d.size())));
    for (int i = 0; i < nb.count; ++i)
      EXPECT_FLOAT_EQ(nb.sq_dist[static_cast<std::size_t>(i)], d[static_cast<std::size_t>(i)]);
  }
}

TEST(VoxelMap, MemoryIsBoundedAndTheLeastRecentlyUpdatedVoxelsGoFirst) {
  VoxelMapOptions o;
  o.voxel_size = 1.0;
  o.capacity = 500;
  VoxelMap map(o);
  const std::size_t bytes = map.bytes();
  // A 1 km straight flight: one new voxel per metre, ten times the capacity.
  for (int x = 0; x < 5000; ++x) {
    map.add({Eigen::Vector3f(x + 0.5f, 0.5f, 0.5f), Eigen::Vector3f(x + 0.5f, 0.5f, 0.7f)});
    ASSERT_LE(map.voxels(), o.capacity);
  }
  EXPECT_EQ(map.voxels(), o.capacity);
  EXPECT_EQ(map.evictions(), 5000u - o.capacity);
  EXPECT_EQ(map.points(), 2 * o.capacity);
  EXPECT_EQ(map.bytes(), bytes);  // fixed at construction
  EXPECT_TRUE(map.contains({4999.5f, 0.5f, 0.5f}));
  EXPECT_TRUE(map.contains({4500.5f, 0.5f, 0.5f}));
  EXPECT_FALSE(map.contains({4499.5f, 0.5f, 0.5f}));
  EXPECT_FALSE(map.contains({0.5f, 0.5f, 0.5f}));
  // Re-observing an old voxel refreshes it: it survives the next eviction.
  map.add({Eigen::Vector3f(4500.5f, 0.5f, 0.5f)});
  map.add({Eigen::Vector3f(6000.5f, 0.5f, 0.5f)});
  EXPECT_TRUE(map.contains({4500.5f, 0.5f, 0.5f}));
  EXPECT_FALSE(map.contains({4501.5f, 0.5f, 0.5f}));
}

TEST(VoxelMap, RejectsNearDuplicatesAndFullVoxels) {
  VoxelMapOptions o;
  o.max_points_per_voxel = 3;
  o.min_point_distance = 0.1;
  VoxelMap map(o);
  map.add({{0.1f, 0.1f, 0.1f}, {0.15f, 0.1f, 0.1f}});  // second: 5 cm from the first
  EXPECT_EQ(map.points(), 1u);
  map.add({{0.3f, 0.1f, 0.1f}, {0.1f, 0.3f, 0.1f}, {0.1f, 0.1f, 0.3f}});
  EXPECT_EQ(map.points(), 3u);  // the voxel is full
}

TEST(PlaneFit, RecoversANoisyPlane) {
  std::mt19937 rng(7);
  std::normal_distribution<float> noise(0.0f, 0.005f);
  std::uniform_real_distribution<float> u(-0.3f, 0.3f);
  const Eigen::Vector3d n = Eigen::Vector3d(0.3, -0.5, 0.8).normalized();
  const double d = -1.7;
  const Eigen::Vector3d a = n.unitOrthogonal(), b = n.cross(a);
  double max_angle = 0.0, max_offset = 0.0, sum_angle = 0.0;
  for (int trial = 0; trial < 100; ++trial) {
    Eigen::Vector3f pts[8];
    for (auto& p : pts)
      p = (-d * n + u(rng) * a + u(rng) * b + noise(rng) * n).cast<float>() +
          Eigen::Vector3f(0, 0, 0);
    const Plane pl = fit_plane(pts, 8, 0.1);
    ASSERT_TRUE(pl.valid);
    const double s = pl.n.dot(n) > 0 ? 1.0 : -1.0;
    const double angle = std::acos(std::min(1.0, s * pl.n.dot(n)));
    max_angle = std::max(max_angle, angle);
    sum_angle += angle;
    max_offset = std::max(max_offset, std::abs(s * pl.d - d));
  }
  // Least squares predicts a tilt std of sigma / (spread sqrt(n)) = 0.005 /
  // (0.17 sqrt(8)) = 0.010 rad per axis: mean angle ~0.013 rad.
  EXPECT_LT(sum_angle / 100, 0.02);
  EXPECT_LT(max_angle, 0.1);
  EXPECT_LT(max_offset, 0.012);
}

TEST(PlaneFit, RejectsPointsOffThePlaneAndCollinearPoints) {
  Eigen::Vector3f curved[5] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {0.5f, 0.5f, 0.4f}};
  EXPECT_FALSE(fit_plane(curved, 5, 0.1).valid);
  Eigen::Vector3f line[4] = {{0, 0, 0}, {1, 1, 1}, {2, 2, 2}, {3, 3, 3}};
  EXPECT_FALSE(fit_plane(line, 4, 0.1).valid);
}

TEST(PlaneFit, ReportsTheMeanSquaredDistanceOfItsPoints) {
  // Corners of the unit square alternately 2 cm above and below z = 0: by
  // symmetry the fit is z = 0 and every point is 2 cm from it.
  const float e = 0.02f;
  Eigen::Vector3f pts[4] = {{0, 0, e}, {1, 0, -e}, {0, 1, -e}, {1, 1, e}};
  const Plane pl = fit_plane(pts, 4, 0.1);
  ASSERT_TRUE(pl.valid);
  EXPECT_NEAR(std::abs(pl.n.z()), 1.0, 1e-9);
  EXPECT_NEAR(pl.mean_sq_distance, double(e) * e, 1e-9);
  EXPECT_NEAR(pl.max_distance, e, 1e-7);
}
