#include <gtest/gtest.h>

#include <random>

#include "amflow/wbmpc/force_observer.hpp"

namespace amflow::wbmpc {
namespace {

// A point mass under a PD force and a constant external force d, integrated
// exactly between 100 Hz control steps: the observer must find d.
struct PointMass {
  double m = 3.9;
  Eigen::Vector3d p = Eigen::Vector3d::Zero(), v = Eigen::Vector3d::Zero();
  void step(const Eigen::Vector3d& f, const Eigen::Vector3d& d, double h) {
    const Eigen::Vector3d a = (f + d) / m;
    p += v * h + 0.5 * a * h * h;
    v += a * h;
  }
};

TEST(ForceObserver, ConvergesToAConstantExternalForceInClosedLoop) {
  const Eigen::Vector3d d(2.0, -1.5, 0.8);  // N: a steady wind
  ForceDisturbanceObserver obs(3.9, 0.5, Eigen::Vector3d::Constant(10.0));
  PointMass pm;
  const double h = 0.01;
  for (int k = 0; k < 500; ++k) {
    const Eigen::Vector3d f_pd = -pm.m * (4.0 * pm.p + 4.0 * pm.v);
    obs.update(k * h, pm.v, f_pd);
    const Eigen::Vector3d f = f_pd - obs.estimate();
    obs.set_last_force(f);
    pm.step(f, d, h);
  }
  EXPECT_LT((obs.estimate() - d).norm(), 1e-3) << obs.estimate().transpose();
  // With the estimate subtracted the PD has no steady offset; without it
  // the offset would be d / (4 m) = 0.13 m in x.
  EXPECT_LT(pm.p.norm(), 1e-3) << pm.p.transpose();
}

TEST(ForceObserver, NoisyVelocityGivesABoundedEstimate) {
  // 5 mm/s white velocity noise at 100 Hz (a mocap-grade estimate): with
  // d = 0 the estimate must stay small, well under the force bounds.
  ForceDisturbanceObserver obs(3.9, 1.0, Eigen::Vector3d::Constant(10.0));
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n(0.0, 0.005);
  double worst = 0;
  for (int k = 0; k < 3000; ++k) {
    obs.update(k * 0.01, Eigen::Vector3d(n(rng), n(rng), n(rng)), Eigen::Vector3d::Zero());
    if (k > 500) worst = std::max(worst, obs.estimate().cwiseAbs().maxCoeff());
  }
  // Analytic: per-sample noise m sqrt(2) sigma / h = 2.76 N; the low-pass
  // keeps a fraction sqrt(beta / (2 - beta)) ~ 0.07 of it (std ~0.2 N).
  EXPECT_LT(worst, 1.0);
  EXPECT_GT(worst, 0.05);  // it does see the noise: the test can fail
}

TEST(ForceObserver, ClampsAndIgnoresBadInput) {
  ForceDisturbanceObserver obs(1.0, 0.1, Eigen::Vector3d(1.0, 2.0, 3.0));
  obs.update(0.0, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  for (int k = 1; k < 200; ++k)  // a huge observed force: 100 N in every axis
    obs.update(k * 0.01, Eigen::Vector3d::Constant(k * 1.0), Eigen::Vector3d::Zero());
  EXPECT_DOUBLE_EQ(obs.estimate().x(), 1.0);
  EXPECT_DOUBLE_EQ(obs.estimate().y(), 2.0);
  EXPECT_DOUBLE_EQ(obs.estimate().z(), 3.0);
  const Eigen::Vector3d before = obs.estimate();
  obs.update(5.0, Eigen::Vector3d::Constant(std::nan("")), Eigen::Vector3d::Zero());
  obs.update(1.0, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());  // time went back
  EXPECT_EQ(obs.estimate(), before);
  EXPECT_TRUE(obs.estimate().allFinite());
}

TEST(ForceObserver, OffStaysZero) {
  ForceDisturbanceObserver obs(3.9, 0.0, Eigen::Vector3d::Constant(10.0));
  for (int k = 0; k < 100; ++k)
    obs.update(k * 0.01, Eigen::Vector3d::Constant(k * 0.1), Eigen::Vector3d::Zero());
  EXPECT_EQ(obs.estimate(), Eigen::Vector3d::Zero());
}

TEST(ForceObserver, PausedUpdatesKeepTheEstimateAndResumeFromFreshSamples) {
  // While paused (a contact explains the motion) the estimate holds; on
  // resuming, the first difference uses the last paused sample, not the one
  // before the pause (which would see the whole pause's motion at once).
  ForceDisturbanceObserver obs(2.0, 0.2, Eigen::Vector3d::Constant(10.0));
  const Eigen::Vector3d d(1.0, 0.0, -0.5);
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
  const double h = 0.01;
  int k = 0;
  // Sample k's velocity comes from the acceleration acting since sample k-1.
  auto sample = [&](const Eigen::Vector3d& accel, bool integrate) {
    if (k > 0) v += accel * h;
    obs.update(k * h, v, Eigen::Vector3d::Zero(), integrate);
    ++k;
  };
  while (k < 300) sample(d / 2.0, true);
  const Eigen::Vector3d learnt = obs.estimate();
  EXPECT_LT((learnt - d).norm(), 1e-6);
  // Paused: the vehicle is pushed hard (10 m/s^2) and its force says nothing.
  while (k < 400) sample(Eigen::Vector3d(10.0, 0, 0), false);
  EXPECT_EQ(obs.estimate(), learnt);
  // Resumed with the wind alone: the estimate stays at it.
  while (k < 410) sample(d / 2.0, true);
  EXPECT_LT((obs.estimate() - d).norm(), 1e-6);
}

TEST(ForceObserver, AgainstAWallItWindsUpUnlessTheHeldBackDirectionIsBlocked) {
  // A point mass pressed on a wall at x = 0 by a P law toward x_ref = 1 cm
  // past it (what the governed MPC does), with a lateral wind in y. The wall
  // takes whatever x force is sent, so v.x = 0 and the observed x force is
  // -f_sent.x: the plain observer integrates the push, d.x' = -f_pd.x / tau
  // (analytic: at -0.39 N / s until its 6 N bound), and the vehicle pushes
  // f_pd + 6 N. Blocked along +x the estimate gets no added push (d.x stays
  // at 0 exactly), while the wind across it is still learnt.
  const double m = 3.9, h = 0.01, k_p = 156.0;  // k_p: 1.56 N at 1 cm
  const Eigen::Vector3d wind(0.0, 1.5, 0.0);
  auto press = [&](const Eigen::Vector3d& blocked, double* push) {
    ForceDisturbanceObserver obs(m, 1.0, Eigen::Vector3d(6.0, 6.0, 10.0));
    Eigen::Vector3d p = Eigen::Vector3d::Zero(), v = Eigen::Vector3d::Zero();
    for (int k = 0; k < 2000; ++k) {  // 20 s
      Eigen::Vector3d f_pd = -m * (4.0 * p + 4.0 * v);
      f_pd.x() = k_p * (0.01 - p.x());
      obs.update(k * h, v, f_pd, true, blocked);
      const Eigen::Vector3d f = f_pd - obs.estimate();
      obs.set_last_force(f);
      *push = f.x();
      Eigen::Vector3d a = (f + wind) / m;
      a.x() = 0.0;  // the wall's reaction balances any push in x
      p += v * h + 0.5 * a * h * h;
      v += a * h;
    }
    return obs.estimate();
  };
  double push_plain = 0, push_blocked = 0;
  const Eigen::Vector3d plain = press(Eigen::Vector3d::Zero(), &push_plain);
  const Eigen::Vector3d blocked = press(Eigen::Vector3d::UnitX(), &push_blocked);
  EXPECT_DOUBLE_EQ(plain.x(), -6.0);  // wound up to the bound (in ~15 s)
  EXPECT_NEAR(push_plain, 1.56 + 6.0, 1e-9);
  EXPECT_EQ(blocked.x(), 0.0);
  EXPECT_NEAR(push_blocked, 1.56, 1e-9);
  EXPECT_NEAR(blocked.y(), wind.y(), 1e-3);  // across the block: learnt as before
  EXPECT_NEAR(plain.y(), wind.y(), 1e-3);
}

TEST(ForceObserver, ABlockedDirectionStillLetsTheEstimateRelax) {
  // A learnt push along the blocked direction (d.x < 0 adds push along +x)
  // may decay when the observations say so; only growth is refused. And a
  // direction that is not unit (or not finite) blocks nothing.
  ForceDisturbanceObserver obs(1.0, 0.1, Eigen::Vector3d::Constant(10.0));
  const double h = 0.01;
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
  int k = 0;
  auto sample = [&](double accel_x, const Eigen::Vector3d& blocked) {
    if (k > 0) v.x() += accel_x * h;
    obs.update(k * h, v, Eigen::Vector3d::Zero(), true, blocked);
    ++k;
  };
  while (k < 200) sample(-2.0, Eigen::Vector3d::Zero());
  EXPECT_NEAR(obs.estimate().x(), -2.0, 1e-6);
  while (k < 400) sample(-4.0, Eigen::Vector3d::UnitX());  // would grow the push: refused
  EXPECT_NEAR(obs.estimate().x(), -2.0, 1e-6);
  while (k < 600) sample(-4.0, Eigen::Vector3d(2.0, 0, 0));  // not unit: no block
  EXPECT_NEAR(obs.estimate().x(), -4.0, 1e-6);
  while (k < 800) sample(0.0, Eigen::Vector3d::UnitX());  // relaxes toward 0
  EXPECT_NEAR(obs.estimate().x(), 0.0, 1e-6);
}

}  // namespace
}  // namespace amflow::wbmpc
