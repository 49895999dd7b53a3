// The human-like demonstrator: starts where the hand is, ends aligned in the
// hole, moves smoothly, and differs between seeds.
#include <gtest/gtest.h>

#include "human_demo.hpp"

using namespace amflow;
using namespace amflow::task;

namespace {
Eigen::Isometry3d hole() {
  Eigen::Isometry3d H = Eigen::Isometry3d::Identity();
  H.translation() = Eigen::Vector3d(1.2, 0.1, 1.3);
  H.linear() = Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return H;
}
Eigen::Isometry3d start() {
  Eigen::Isometry3d S = Eigen::Isometry3d::Identity();
  S.translation() = Eigen::Vector3d(0.5, -0.2, 1.2);
  S.linear() = Eigen::AngleAxisd(-0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return S;
}
const Eigen::Vector3d kTool(0.18, 0, 0);
HumanDemonstration demo(std::uint64_t seed, const HumanDemoParams& p = {}) {
  Rng rng(seed);
  return HumanDemonstration(p, rng, 1.0, start(), kTool, hole());
}
}  // namespace

TEST(HumanDemo, StartsAtTheHandAndEndsAlignedInTheHole) {
  HumanDemoParams still;
  still.tremor = still.tremor_angle = 0.0;
  const auto d = demo(4, still);
  EXPECT_LT((d.at(1.0).translation() - start().translation()).norm(), 1e-12);
  const Eigen::Isometry3d end = d.at(d.end_time() + 1.0);
  const Eigen::Vector3d tip = end * kTool;
  const Eigen::Vector3d axis = hole().linear().col(0);
  const Eigen::Vector3d rel = tip - hole().translation();
  const double depth = axis.dot(rel);
  EXPECT_GE(depth, still.depth_min - 1e-9);
  EXPECT_LE(depth, still.depth_max + 1e-9);
  EXPECT_LT((rel - depth * axis).norm(),
            1e-9);  // on the axis: the correction removed the aiming error
  EXPECT_LT((end.linear() - hole().linear()).norm(), 1e-9);
  // The reach was aimed off the axis (the error the correction removes).
  const Eigen::Vector3d aim_tip = d.aimed_pose() * kTool - hole().translation();
  EXPECT_GT((aim_tip - axis.dot(aim_tip) * axis).norm(), 1e-4);
}

TEST(HumanDemo, MovesSmoothlyWithBoundedSpeed) {
  const auto d = demo(9);
  const double dt = 0.001;
  double vmax = 0.0, jump = 0.0;
  Eigen::Vector3d prev = d.at(0.0).translation();
  for (double t = dt; t < d.end_time() + 1.0; t += dt) {
    const Eigen::Vector3d p = d.at(t).translation();
    vmax = std::max(vmax, (p - prev).norm() / dt);
    jump = std::max(jump, (p - prev).norm());
    prev = p;
  }
  EXPECT_LT(vmax, 1.0);   // a hand, not a teleport (min-jerk peaks at 1.875x the mean speed)
  EXPECT_GT(vmax, 0.05);  // it does move
  EXPECT_LT(jump, 1e-3);  // no discontinuity at the phase boundaries
}

TEST(HumanDemo, SeedsGiveDifferentDemonstrationsAndASeedTheSameOne) {
  const auto a = demo(1), b = demo(2), a2 = demo(1);
  EXPECT_NE(a.end_time(), b.end_time());
  EXPECT_GT((a.at(3.0).translation() - b.at(3.0).translation()).norm(), 1e-3);
  EXPECT_EQ(a.at(3.0).translation(), a2.at(3.0).translation());
}

TEST(HumanDemo, TremorIsSmallAndPresent) {
  HumanDemoParams still;
  still.tremor = still.tremor_angle = 0.0;
  const auto calm = demo(5, still), shaky = demo(5);
  double worst = 0.0, sum = 0.0;
  int n = 0;
  for (double t = 2.0; t < calm.end_time(); t += 0.01, ++n) {
    const double e = (calm.at(t).translation() - shaky.at(t).translation()).norm();
    worst = std::max(worst, e);
    sum += e;
  }
  EXPECT_LT(worst,
            3.0 * HumanDemoParams{}.tremor * std::sqrt(3.0));  // bounded by the sinusoids' sum
  EXPECT_GT(sum / n, 1e-4);
}

TEST(HumanDemo, WobbleLeavesTheIntendedPathWhileReachingAndIsGoneBeforeThePush) {
  HumanDemoParams p;
  p.wobble = 0.015;
  p.wobble_angle = 0.02;
  const auto plain = demo(6), wobbly = demo(6, p);
  // Without wobble, the device goes where the person means; the wobble's
  // draws come after every other one, so the intended path is unchanged.
  for (double t = 1.0; t < plain.end_time() + 1.0; t += 0.05) {
    EXPECT_EQ(plain.at(t).translation(), plain.intended(t).translation());
    EXPECT_LT((wobbly.intended(t).translation() - plain.at(t).translation()).norm(), 1e-12);
  }
  // While reaching it wanders off by up to its three sinusoids' sum; the
  // push (after the correction and the hold) is on the intended path.
  double worst = 0.0, sum = 0.0;
  int n = 0;
  const double push_start = wobbly.end_time() - 2.0;  // the push lasts > 2 s at <= 6 cm/s
  for (double t = 1.0; t < wobbly.end_time() + 1.0; t += 0.01) {
    const double e = (wobbly.at(t).translation() - wobbly.intended(t).translation()).norm();
    if (t >= push_start) {
      EXPECT_EQ(e, 0.0) << "t = " << t;
    } else {
      worst = std::max(worst, e);
      sum += e;
      ++n;
    }
  }
  EXPECT_LT(worst, std::sqrt(3.0) * p.wobble * std::sqrt(3.0));
  EXPECT_GT(sum / n, 0.002);  // it does wander, by millimetres to centimetres
}
