// The guards' reaction law, the command clamp and the cross-fade, against
// hand-computed values.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "amflow/control/blend.hpp"
#include "amflow/control/command_limits.hpp"
#include "amflow/control/safe_reaction.hpp"

using namespace amflow;
using control::SafetyPhase;
using control::StateUse;

namespace {
msgs::BaseState state(Eigen::Vector3d p, Eigen::Vector3d v, Eigen::Vector3d eta,
                      Eigen::Vector3d omega) {
  msgs::BaseState s;
  s.p = p;
  s.v = v;
  s.eta = eta;
  s.omega = omega;
  return s;
}
const double kNan = std::numeric_limits<double>::quiet_NaN();
}  // namespace

TEST(SafeReaction, FullStateHoldIsBasePdToTheAnchor) {
  const control::BasePd pd;
  const control::HoldAnchor a{{1.0, 2.0, 1.5}, 0.3, {}};
  const auto s = state({1.1, 1.9, 1.45}, {0.1, 0, 0}, {0.02, -0.01, 0.25}, {0.1, 0, 0});
  const control::SafetyOptions o;
  const auto w = control::safe_wrench(pd, StateUse::kFull, s, a, SafetyPhase::kHold, 0.0, o);
  // f = m (kp e_p + kd e_v) = 3.9 (9 (-0.1, 0.1, 0.05) + 5.4 (-0.1, 0, 0)).
  EXPECT_NEAR(w.f.x(), 3.9 * (9 * -0.1 + 5.4 * -0.1), 1e-12);
  EXPECT_NEAR(w.f.y(), 3.9 * 0.9, 1e-12);
  EXPECT_NEAR(w.f.z(), 3.9 * 0.45, 1e-12);
  const auto ref = pd.compute(s, a.position, Eigen::Vector3d::Zero(), 0.3);
  EXPECT_LT((w.tau - ref.tau).norm(), 1e-15);
}

TEST(SafeReaction, TheDescentTargetSinksAtDescentSpeedAndNeverLeadsTooFar) {
  control::SafetyOptions o;  // 0.3 m/s, lead 0.2 m
  const Eigen::Vector3d anchor(0, 0, 1.5);
  auto t = control::hold_target(anchor, SafetyPhase::kDescend, 1.0, o, 1.3);
  EXPECT_NEAR(t.position.z(), 1.2, 1e-12);  // 1.5 - 0.3 * 1
  EXPECT_NEAR(t.velocity.z(), -0.3, 1e-12);
  // On the ground at z = 0.05: 1.5 - 0.3 * 10 = -1.5, clamped to 0.05 - 0.2.
  t = control::hold_target(anchor, SafetyPhase::kDescend, 10.0, o, 0.05);
  EXPECT_NEAR(t.position.z(), -0.15, 1e-12);
  // The push on the ground, v = 0: m (kp 0.2 + kd 0.3), below the weight.
  const control::BasePd pd;
  const auto s = state({0, 0, 0.05}, {0, 0, 0}, {0, 0, 0}, {0, 0, 0});
  const auto w = control::safe_wrench(pd, StateUse::kFull, s, {anchor, 0.0, {}},
                                      SafetyPhase::kDescend, 10.0, o);
  EXPECT_NEAR(w.f.z(), -3.9 * (9 * 0.2 + 5.4 * 0.3), 1e-12);
  EXPECT_LT(-w.f.z(), 3.9 * 9.81);
  EXPECT_EQ(control::hold_target(anchor, SafetyPhase::kHold, 10.0, o, 0.0).position, anchor);
}

TEST(SafeReaction, AttitudeOnlyDampsVelocityAndLevelsWithoutThePosition) {
  const control::BasePd pd;
  const control::SafetyOptions o;
  const control::HoldAnchor a{{0, 0, 1.5}, 0.0, {}};
  // The position is wrong by metres: it must not matter.
  auto s = state({5, -3, 9}, {0.2, 0, -0.1}, {0.1, 0, 0}, {0, 0.2, 0});
  auto w = control::safe_wrench(pd, StateUse::kAttitudeOnly, s, a, SafetyPhase::kDescend, 1.0, o);
  EXPECT_NEAR(w.f.x(), 3.9 * 5.4 * -0.2, 1e-12);
  EXPECT_NEAR(w.f.z(), 3.9 * 5.4 * (-0.3 + 0.1), 1e-12);
  const auto ref = pd.compute(s, s.p, Eigen::Vector3d::Zero(), 0.0);
  EXPECT_LT((w.tau - ref.tau).norm(), 1e-15);
  EXPECT_LT(w.tau.x(), 0.0);  // rolls back to level
  s.v = Eigen::Vector3d(kNan, 0, 0);
  w = control::safe_wrench(pd, StateUse::kAttitudeOnly, s, a, SafetyPhase::kHold, 0.0, o);
  EXPECT_EQ(w.f, Eigen::Vector3d::Zero());
}

TEST(SafeReaction, WithoutAnyStateItHoversThenThrustsSlightlyBelowHoverUntilDescending) {
  const control::BasePd pd;
  const control::SafetyOptions o;  // 0.3 m/s
  const auto s = state({kNan, 0, 0}, {0, 0, 0}, {0.3, 0, 0}, {1, 0, 0});
  const control::HoldAnchor a{{0, 0, 1.5}, 0.0, {0, 0, 0.0}, {0.0, 0.4, 0.0}};
  auto w = control::safe_wrench(pd, StateUse::kNone, s, a, SafetyPhase::kHold, 0.0, o);
  EXPECT_EQ(w.f, Eigen::Vector3d::Zero());
  EXPECT_EQ(w.tau, Eigen::Vector3d(0.0, 0.4, 0.0));  // the trim, whatever the attitude
  // a = 0.05 g: it takes 0.3 / (0.05 * 9.81) = 0.6116 s to reach 0.3 m/s.
  const double t_acc = 0.3 / (0.05 * 9.81);
  w = control::safe_wrench(pd, StateUse::kNone, s, a, SafetyPhase::kDescend, t_acc - 0.01, o);
  EXPECT_NEAR(w.f.z(), -0.05 * 3.9 * 9.81, 1e-12);
  w = control::safe_wrench(pd, StateUse::kNone, s, a, SafetyPhase::kDescend, t_acc + 0.01, o);
  EXPECT_EQ(w.f, Eigen::Vector3d::Zero());
}

TEST(SafeReaction, TheTrimIsAFirstOrderLowPassOfTheTorque) {
  Eigen::Vector3d trim = Eigen::Vector3d::Zero();
  for (int i = 0; i < 100; ++i) control::update_trim(trim, Eigen::Vector3d(1, 0, 0), 0.01);
  EXPECT_NEAR(trim.x(), 1.0 - std::exp(-1.0 / 2.0), 1e-12);  // 1 s of a 2 s lag
  control::update_trim(trim, Eigen::Vector3d(kNan, 0, 0), 0.01);
  EXPECT_TRUE(trim.allFinite());
}

TEST(SafeReaction, StateUseFollowsTheWatchdogAndTheSample) {
  control::Watchdog w(0.1);
  auto s = state({0, 0, 1}, {0, 0, 0}, {0, 0, 0}, {0, 0, 0});
  EXPECT_EQ(control::state_use(w, nullptr), StateUse::kNone);
  w.observe(Time::from_seconds(0.0), true);
  w.update(Time::from_seconds(0.0));
  EXPECT_EQ(control::state_use(w, &s), StateUse::kFull);
  s.flags = msgs::BaseState::kUnreliable;
  w.observe(Time::from_seconds(0.2), false);
  w.update(Time::from_seconds(0.2));
  EXPECT_EQ(control::state_use(w, &s), StateUse::kAttitudeOnly);
  w.update(Time::from_seconds(0.5));  // nothing since 0.2 s
  EXPECT_EQ(control::state_use(w, &s), StateUse::kNone);
}

TEST(SafeReaction, IsFiniteAndBoundedForAnyInput) {
  const control::BasePd pd;  // |f| <= 15 N, |tau| <= 3 N m
  const control::SafetyOptions o;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1e6, 1e6);
  std::bernoulli_distribution nan(0.1);
  auto r = [&] { return nan(rng) ? kNan : u(rng); };
  for (int i = 0; i < 2000; ++i) {
    const auto s = state({r(), r(), r()}, {r(), r(), r()}, {r(), r(), r()}, {r(), r(), r()});
    const control::HoldAnchor a{{r(), r(), r()}, r(), {r(), r(), r()}, {r(), r(), r()}};
    for (StateUse use : {StateUse::kFull, StateUse::kAttitudeOnly, StateUse::kNone})
      for (SafetyPhase p : {SafetyPhase::kHold, SafetyPhase::kDescend}) {
        const auto w = control::safe_wrench(pd, use, s, a, p, std::abs(u(rng)) * 1e-5, o);
        ASSERT_TRUE(w.f.allFinite() && w.tau.allFinite());
        ASSERT_LE(w.f.norm(), 15.0 + 1e-9);
        ASSERT_LE(w.tau.norm(), 3.0 + 1e-9);
      }
  }
}

TEST(CommandLimits, ClampsEveryComponentAndReplacesNonFiniteValues) {
  control::CommandLimits l;
  l.max_force = {15, 15, 30};
  l.max_torque = {2, 2, 2};
  Eigen::Vector3d f(20, kNan, -40), tau(0.5, -3, 1);
  double q[2] = {kNan, 2.0};
  const double safe[2] = {0.1, 0.2}, lo[2] = {-1, -1}, hi[2] = {1, 1};
  EXPECT_TRUE(control::clamp_command(f, tau, q, safe, lo, hi, 2, l));
  EXPECT_EQ(f, Eigen::Vector3d(15, 0, -30));
  EXPECT_EQ(tau, Eigen::Vector3d(0.5, -2, 1));
  EXPECT_EQ(q[0], 0.1);
  EXPECT_EQ(q[1], 1.0);
  EXPECT_FALSE(control::clamp_command(f, tau, q, safe, lo, hi, 2, l));  // now within
  l.max_force_norm = 10;
  EXPECT_TRUE(control::clamp_command(f, tau, q, safe, lo, hi, 2, l));
  EXPECT_NEAR(f.norm(), 10.0, 1e-12);
  EXPECT_NEAR(f.x() / f.z(), -0.5, 1e-12);  // direction kept
}

TEST(Blend, RampsLinearlyBothWays) {
  control::Blend b(0.3);
  b.update(true, 0.1);
  EXPECT_NEAR(b.weight(), 1.0 / 3.0, 1e-12);
  EXPECT_NEAR(b.mix(0.0, 3.0), 1.0, 1e-12);
  b.update(true, 1.0);
  EXPECT_EQ(b.weight(), 1.0);
  b.update(false, 0.15);
  EXPECT_NEAR(b.weight(), 0.5, 1e-12);
  control::Blend at_once(0.0);
  at_once.update(true, 0.0);
  EXPECT_EQ(at_once.weight(), 1.0);
}
