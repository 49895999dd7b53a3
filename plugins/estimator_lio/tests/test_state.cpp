// The state manifold: boxplus / boxminus are inverse to each other, S2 keeps
// the gravity norm, the tangent basis is orthonormal and perpendicular to g.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "amflow/lio/state.hpp"
#include "amflow/math/rotation.hpp"

using namespace amflow::lio;

namespace {
State random_state(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  auto v3 = [&] { return Eigen::Vector3d(n(rng), n(rng), n(rng)); };
  State x;
  x.R = amflow::math::so3_exp(v3());
  x.p = v3();
  x.R_IL = amflow::math::so3_exp(0.3 * v3());
  x.t_IL = 0.1 * v3();
  x.v = v3();
  x.bg = 0.01 * v3();
  x.ba = 0.1 * v3();
  x.g = 9.81 * (Eigen::Vector3d(0, 0, -1) + 0.3 * v3()).normalized();
  return x;
}
ErrorVector random_delta(std::mt19937& rng, double scale) {
  std::normal_distribution<double> n(0.0, scale);
  ErrorVector d;
  for (int i = 0; i < kDim; ++i) d(i) = n(rng);
  return d;
}
}  // namespace

TEST(LioState, PlusThenMinusReturnsTheDelta) {
  std::mt19937 rng(1);
  for (int trial = 0; trial < 200; ++trial) {
    const State x = random_state(rng);
    const ErrorVector d = random_delta(rng, 0.5);  // rotations well below pi
    const ErrorVector back = x.plus(d).minus(x);
    EXPECT_LT((back - d).cwiseAbs().maxCoeff(), 1e-9) << "trial " << trial;
  }
}

TEST(LioState, MinusThenPlusReturnsTheOtherState) {
  std::mt19937 rng(2);
  for (int trial = 0; trial < 200; ++trial) {
    const State x = random_state(rng);
    const State y = x.plus(random_delta(rng, 0.4));
    const State z = x.plus(y.minus(x));
    EXPECT_LT((z.R - y.R).norm(), 1e-9);
    EXPECT_LT((z.g - y.g).norm(), 1e-9);
    EXPECT_LT((z.R_IL - y.R_IL).norm(), 1e-9);
    EXPECT_LT((z.p - y.p).norm() + (z.v - y.v).norm() + (z.ba - y.ba).norm(), 1e-12);
  }
}

TEST(LioState, GravityStaysOnItsSphereAndTheBasisIsTangent) {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 100; ++trial) {
    const State x = random_state(rng);
    const auto B = s2_basis(x.g);
    EXPECT_LT((B.transpose() * B - Eigen::Matrix2d::Identity()).norm(), 1e-12);
    EXPECT_LT((x.g.transpose() * B).norm(), 1e-9);
    const Eigen::Vector3d g2 = s2_plus(x.g, Eigen::Vector2d(0.7, -0.4));
    EXPECT_NEAR(g2.norm(), x.g.norm(), 1e-9);
  }
}

TEST(LioState, S2PlusJacobianMatchesFiniteDifferences) {
  const Eigen::Vector3d g = 9.81 * Eigen::Vector3d(0.1, -0.2, -1).normalized();
  const auto J = s2_plus_jacobian(g);
  const double h = 1e-6;
  for (int i = 0; i < 2; ++i) {
    Eigen::Vector2d d = Eigen::Vector2d::Zero();
    d(i) = h;
    const Eigen::Vector3d fd = (s2_plus(g, d) - s2_plus(g, -d)) / (2 * h);
    EXPECT_LT((fd - J.col(i)).norm(), 1e-6);
  }
}

TEST(LioState, TheGravityBasisIsSmoothAroundDown) {
  // Two gravity directions 0.01 degrees apart whose |x| and |y| components
  // swap order: their tangent bases must be as close as the directions are
  // (a basis that jumps would rotate the covariance's gravity rows).
  const Eigen::Vector3d g1 = 9.81 * Eigen::Vector3d(1e-4, -2e-4, -1).normalized();
  const Eigen::Vector3d g2 = 9.81 * Eigen::Vector3d(2e-4, -1e-4, -1).normalized();
  EXPECT_LT((s2_basis(g1) - s2_basis(g2)).norm(), 1e-3);
  // At -z it is the world's x and y axes.
  const auto B = s2_basis(Eigen::Vector3d(0, 0, -9.81));
  EXPECT_LT((B.col(0) - Eigen::Vector3d::UnitX()).norm(), 1e-12);
  EXPECT_LT((B.col(1) - Eigen::Vector3d::UnitY()).norm(), 1e-12);
  // And tangent and orthonormal over the whole lower hemisphere up to 85 deg.
  for (double th = 0.0; th < 1.48; th += 0.1)
    for (double ph = 0.0; ph < 6.3; ph += 0.5) {
      const Eigen::Vector3d g(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph),
                              -std::cos(th));
      const auto b = s2_basis(g);
      EXPECT_LT((b.transpose() * b - Eigen::Matrix2d::Identity()).norm(), 1e-12);
      EXPECT_LT((g.transpose() * b).norm(), 1e-12);
    }
}
