// The IEKF scan-to-map update on synthetic scenes with exact geometry: from
// a prior 15 cm and 2 degrees off it converges to the true pose; over a bare
// floor it flags the three unobservable directions as degenerate; a residual
// counts less the worse its plane fits its neighbours.
#include <gtest/gtest.h>

#include "amflow/lio/registration.hpp"
#include "amflow/lio/scan_matcher.hpp"
#include "amflow/math/rotation.hpp"
#include "synthetic_scene.hpp"

using namespace amflow::lio;
using amflow::math::so3_exp;
using amflow::math::so3_log;

namespace {
VoxelMap build_map(const test::Scene& s) {
  VoxelMapOptions o;
  o.capacity = 200000;
  VoxelMap map(o);
  map.add(s.sample(200000, 1));
  return map;
}
std::vector<Eigen::Vector3f> scan_from(const test::Scene& s, const Eigen::Matrix3d& R,
                                       const Eigen::Vector3d& p, int n, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0, 1), noise(0, 0.01);
  std::vector<Eigen::Vector3f> out;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d d = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
    const double r = s.ray(p, R * d);
    if (r < 40) out.push_back((d * (r + noise(rng))).cast<float>());
  }
  return out;
}
}  // namespace

TEST(Iekf, ConvergesToTheTruePoseInARoom) {
  const test::Scene scene;
  const VoxelMap map = build_map(scene);
  const Eigen::Matrix3d R_true = so3_exp({0.02, -0.03, 0.7});
  const Eigen::Vector3d p_true(1.0, -2.0, 1.6);
  const auto scan = scan_from(scene, R_true, p_true, 3000, 2);
  State x;
  x.R = R_true * so3_exp(Eigen::Vector3d(0.02, -0.015, 0.025));  // ~2 deg
  x.p = p_true + Eigen::Vector3d(0.1, -0.08, 0.07);              // ~15 cm
  Covariance P = Covariance::Identity() * 1e-4;
  P.block<3, 3>(idx::kRot, idx::kRot) *= 0.05 * 0.05 / 1e-4;
  P.block<3, 3>(idx::kPos, idx::kPos) *= 0.2 * 0.2 / 1e-4;
  MatchOptions o;
  o.max_iterations = 10;
  const UpdateSummary s = iekf_update(x, P, scan, map, o);
  EXPECT_TRUE(s.applied);
  EXPECT_TRUE(s.converged) << s.iterations;
  EXPECT_FALSE(s.degenerate) << s.min_eigenvalue;
  EXPECT_GT(s.matched, 1500);
  EXPECT_LT((x.p - p_true).norm(), 0.005);
  EXPECT_LT(so3_log(R_true.transpose() * x.R).norm() * 180 / M_PI, 0.05);
  // The posterior is tighter than the prior, and still a covariance.
  EXPECT_LT(P(idx::kPos, idx::kPos), 1e-4);
  EXPECT_LT((P - P.transpose()).norm(), 1e-12);
}

TEST(Iekf, FlagsABareFloorAsDegenerateAndKeepsThePriorThere) {
  test::Scene scene;
  scene.floor_only = true;
  VoxelMapOptions mo;
  VoxelMap map(mo);
  std::vector<Eigen::Vector3f> floor;
  for (float x = -30; x < 30; x += 0.1f)
    for (float y = -30; y < 30; y += 0.1f) floor.emplace_back(x, y, 0.0f);
  map.add(floor);
  const Eigen::Matrix3d R_true = Eigen::Matrix3d::Identity();
  const Eigen::Vector3d p_true(0.0, 0.0, 2.0);
  const auto scan = scan_from(scene, R_true, p_true, 3000, 3);
  State x;
  x.p = p_true + Eigen::Vector3d(0.05, 0.05, 0.05);
  Covariance P = Covariance::Identity() * 1e-2;
  const UpdateSummary s = iekf_update(x, P, scan, map, MatchOptions{});
  EXPECT_TRUE(s.applied);
  EXPECT_TRUE(s.degenerate);
  // x, y and yaw carry no information; z, roll and pitch do.
  EXPECT_LT(s.eigenvalues(2), 1.0);
  EXPECT_GT(s.eigenvalues(3), 100.0);
  EXPECT_NEAR(x.p.z(), 2.0, 0.005);  // observed: corrected
  EXPECT_NEAR(x.p.x(), 0.05, 0.01);  // unobserved: the prior stays
}

TEST(Registration, SharesTheUpdateAndAlignsAScanFromFarther) {
  const test::Scene scene;
  const VoxelMap map = build_map(scene);
  const Eigen::Matrix3d R_true = so3_exp({0.0, 0.0, 0.1});
  const Eigen::Vector3d p_true(0.4, 0.1, 1.5);
  const auto scan = scan_from(scene, R_true, p_true, 5000, 4);
  Eigen::Isometry3d init = Eigen::Isometry3d::Identity();
  init.translation() = Eigen::Vector3d(0, 0, 1.5);
  MatchOptions o;
  o.max_iterations = 30;
  const RegistrationResult r = register_scan(map, scan, init, o);
  EXPECT_LT((r.map_T_scan.translation() - p_true).norm(), 0.005);
  EXPECT_LT(so3_log(R_true.transpose() * r.map_T_scan.linear()).norm() * 180 / M_PI, 0.05);
}

TEST(Iekf, ResidualWeightFallsWithThePlaneFitsSpread) {
  MatchOptions o;  // point_noise 0.03 m
  o.plane_fit_noise = 3.0;
  Plane exact, rough;
  rough.mean_sq_distance = 0.03 * 0.03;  // neighbours one point_noise off their plane
  EXPECT_DOUBLE_EQ(residual_weight(exact, o), 1.0);
  EXPECT_NEAR(residual_weight(rough, o), 1.0 / (1.0 + 3.0), 1e-12);
  o.plane_fit_noise = 0.0;
  EXPECT_DOUBLE_EQ(residual_weight(rough, o), 1.0);
}
