// The watchdogs and the hold -> descend sequencing on synthetic time series.
#include <gtest/gtest.h>

#include <limits>
#include <regex>

#include "amflow/control/safety_node.hpp"
#include "amflow/control/safety_supervisor.hpp"

using namespace amflow;
using control::SafetyPhase;

namespace {
Time at(double s) { return Time::from_seconds(s); }
}  // namespace

TEST(Watchdog, IsNotArmedBeforeItsFirstGoodSample) {
  control::Watchdog w(0.1);
  EXPECT_FALSE(w.update(at(5.0)));
  w.observe(at(5.0), false);  // only bad ones so far
  EXPECT_FALSE(w.update(at(6.0)));
  EXPECT_FALSE(w.armed());
  EXPECT_TRUE(w.receiving() == false);  // the bad one is 1 s old
}

TEST(Watchdog, FiresWhenTheNewestGoodSampleIsOlderThanTheTimeoutByItsStamp) {
  control::Watchdog w(0.1);
  // 100 Hz samples until 1.0 s, then the same (frozen) sample again and again.
  for (int i = 0; i <= 100; ++i) {
    w.observe(at(0.01 * i), true);
    EXPECT_FALSE(w.update(at(0.01 * i))) << i;
  }
  for (int i = 101; i <= 200; ++i) {
    w.observe(at(1.0), true);  // frozen: the stamp does not move
    w.update(at(0.01 * i));
  }
  EXPECT_TRUE(w.active());
  EXPECT_EQ(w.events(), 1);
  // Active from 1.1 s on (age > 0.1 s) until the last update near 2.0 s.
  EXPECT_NEAR(w.seconds(), 0.9, 0.015);
  EXPECT_NEAR(w.age(), 1.0, 0.015);
}

TEST(Watchdog, UnreliableSamplesDoNotRefreshItButCountAsReceived) {
  control::Watchdog w(0.1);
  w.observe(at(0.0), true);
  w.update(at(0.0));
  w.observe(at(0.15), false);
  EXPECT_TRUE(w.update(at(0.15)));
  EXPECT_TRUE(w.entered());
  EXPECT_TRUE(w.receiving());
  w.observe(at(0.2), true);
  EXPECT_FALSE(w.update(at(0.2)));
  EXPECT_TRUE(w.exited());
  EXPECT_EQ(w.events(), 1);
  EXPECT_NEAR(w.seconds(), 0.05, 1e-9);
}

TEST(Watchdog, ForceActivatesItWhateverTheAge) {
  control::Watchdog w(1.0);
  w.observe(at(0.0), true);
  EXPECT_TRUE(w.update(at(0.01), true));
  EXPECT_FALSE(w.update(at(0.02)));
  EXPECT_EQ(w.events(), 1);
}

TEST(SafetySupervisor, HoldsForHoldTimeThenDescendsAndStaysDescending) {
  control::SafetyOptions o;
  o.state_timeout = 0.1;
  o.hold_time = 2.0;
  control::SafetySupervisor s(o);
  double t = 0.0;
  for (; t < 1.0; t += 0.01) {
    s.state().observe(at(t), true);
    s.joints().observe(at(t), true);
    EXPECT_EQ(s.update(at(t)), SafetyPhase::kNormal);
  }
  // The state stops at ~1.0 s: hold from 1.1 s, descent from 3.1 s.
  SafetyPhase p = SafetyPhase::kNormal;
  double hold_at = -1, descend_at = -1;
  for (; t < 6.0; t += 0.01) {
    s.joints().observe(at(t), true);
    p = s.update(at(t));
    if (p == SafetyPhase::kHold && hold_at < 0) hold_at = t;
    if (p == SafetyPhase::kDescend && descend_at < 0) descend_at = t;
  }
  EXPECT_NEAR(hold_at, 1.1, 0.015);
  EXPECT_NEAR(descend_at, hold_at + 2.0, 0.015);
  EXPECT_NEAR(s.descent_time(at(t)), t - descend_at, 1e-9);
  // The state comes back: the landing goes on (latched).
  for (double u = t; u < t + 1.0; u += 0.01) {
    s.state().observe(at(u), true);
    s.joints().observe(at(u), true);
    EXPECT_EQ(s.update(at(u)), SafetyPhase::kDescend);
  }
  EXPECT_FALSE(s.state().active());
  EXPECT_EQ(s.state().events(), 1);
  EXPECT_FALSE(s.hold_arm());
}

TEST(SafetySupervisor, RecoversFromTheHoldWhenTheInputComesBack) {
  control::SafetySupervisor s;  // plan_timeout 1 s, hold_time 2 s
  s.plan().observe(at(0.0), true);
  EXPECT_EQ(s.update(at(0.5)), SafetyPhase::kNormal);
  EXPECT_EQ(s.update(at(1.05)), SafetyPhase::kHold);
  EXPECT_TRUE(s.phase_changed());
  s.plan().observe(at(1.5), true);
  EXPECT_EQ(s.update(at(1.5)), SafetyPhase::kNormal);
  EXPECT_TRUE(s.phase_changed());
  // Exhausted samples force it at once, even with a fresh stamp.
  s.plan().observe(at(1.6), true);
  EXPECT_EQ(s.update(at(1.6), true), SafetyPhase::kHold);
  EXPECT_EQ(s.plan().events(), 2);
}

TEST(SafetySupervisor, TheJointsGuardOnlyHoldsTheArm) {
  control::SafetySupervisor s;
  s.state().observe(at(0.0), true);
  s.plan().observe(at(0.0), true);
  s.joints().observe(at(0.0), true);
  s.state().observe(at(0.5), true);
  s.plan().observe(at(0.5), true);
  EXPECT_EQ(s.update(at(0.5)), SafetyPhase::kNormal);
  EXPECT_TRUE(s.hold_arm());
  EXPECT_EQ(s.joints().events(), 1);
}

TEST(SafetySupervisor, DisabledItCountsButDoesNotReact) {
  control::SafetyOptions o;
  o.enabled = false;
  control::SafetySupervisor s(o);
  s.state().observe(at(0.0), true);
  EXPECT_EQ(s.update(at(1.0)), SafetyPhase::kNormal);
  EXPECT_TRUE(s.state().active());
  EXPECT_EQ(s.state().events(), 1);
  EXPECT_FALSE(s.hold_arm());
}

TEST(SafetySupervisor, HoldTimeZeroDescendsAtOnce) {
  control::SafetyOptions o;
  o.hold_time = 0.0;
  control::SafetySupervisor s(o);
  s.state().observe(at(0.0), true);
  EXPECT_EQ(s.update(at(0.2)), SafetyPhase::kDescend);
}

TEST(SafetyOptions, NamesTheBadField) {
  control::SafetyOptions o;
  o.plan_timeout = 0.0;
  std::string why;
  EXPECT_FALSE(o.is_valid(&why));
  EXPECT_TRUE(std::regex_search(why, std::regex("^plan_timeout must be > 0 s$"))) << why;
  o = {};
  o.descent_speed = -1;
  EXPECT_FALSE(o.is_valid(&why));
  EXPECT_TRUE(std::regex_search(why, std::regex("descent_speed must be >= 0"))) << why;
  EXPECT_TRUE(control::SafetyOptions{}.is_valid(&why));
}

// (The engine does not deliver a non-finite EePlan or WholeBodyCommand at
// all: those types are guarded. The controllers check anyway.)
TEST(GoodInputs, ANonFiniteOrUnreliableSampleIsNotGood) {
  msgs::BaseState s;
  EXPECT_TRUE(control::good_state(s));
  s.flags = msgs::BaseState::kDegenerate;
  EXPECT_TRUE(control::good_state(s));  // degenerate is still flown on
  s.flags = msgs::BaseState::kUnreliable;
  EXPECT_FALSE(control::good_state(s));
  s.flags = 0;
  s.omega.z() = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(control::good_state(s));
  msgs::EePlan p;
  EXPECT_FALSE(control::good_plan(p));  // no waypoints
  p.waypoints.resize(3);
  EXPECT_TRUE(control::good_plan(p));
  p.waypoints[2].orientation.coeffs().x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(control::good_plan(p));
  msgs::JointState j;
  j.position = {0.1, 0.2};
  EXPECT_TRUE(control::good_joints(j, 2));
  EXPECT_FALSE(control::good_joints(j, 4));
  j.position[1] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(control::good_joints(j, 2));
}
