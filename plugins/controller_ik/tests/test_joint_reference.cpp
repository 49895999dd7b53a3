// The joint reference: rate limit, joint limits, and the sag integral against
// a simulated first-order servo that settles short of its command.
#include <gtest/gtest.h>

#include <cmath>

#include "joint_reference.hpp"

using namespace amflow;

namespace {
const double kLower[2] = {-1.0, -2.0};
const double kUpper[2] = {1.0, 2.0};
}  // namespace

TEST(JointReference, RateLimitsTheGoalAndClampsToTheJointLimits) {
  ik::JointReferenceOptions o;
  o.max_speed = 2.0;
  o.integral_gain = 0.0;
  ik::JointReference r(2, kLower, kUpper, o);
  const double q0[2] = {0.0, 0.0};
  r.reset(q0);
  const double goal[2] = {0.5, 5.0};  // the second is past its upper limit
  for (int k = 1; k <= 10; ++k) {
    r.update(goal, q0, 0.01);
    EXPECT_NEAR(r.reference()[0], 0.02 * k, 1e-12);  // 2 rad/s * 10 ms per step
  }
  for (int k = 0; k < 200; ++k) r.update(goal, q0, 0.01);
  EXPECT_NEAR(r.command()[0], 0.5, 1e-12);
  EXPECT_NEAR(r.command()[1], 2.0, 1e-12);
}

TEST(JointReference, IntegralCancelsASteadyServoSag) {
  // Servo: q' = (q_cmd - sag - q) / tau, the sim's first-order servo with a
  // gravity sag; integrate it exactly per 5 ms step.
  const double sag = 0.07, tau = 0.08, dt = 0.005;
  auto run = [&](double ki) {
    ik::JointReferenceOptions o;
    o.integral_gain = ki;
    ik::JointReference r(1, kLower, kUpper, o);
    double q = 0.3 - sag;
    const double q_start = 0.3, goal = 0.3;
    r.reset(&q_start);
    for (int k = 0; k < 1000; ++k) {  // 5 s
      r.update(&goal, &q, dt);
      q += (r.command()[0] - sag - q) * (1.0 - std::exp(-dt / tau));
    }
    return std::pair{q, r.offset()[0]};
  };
  const auto [q_plain, off_plain] = run(0.0);
  EXPECT_NEAR(q_plain, 0.3 - sag, 1e-9);  // without it the joint stays short
  EXPECT_EQ(off_plain, 0.0);
  const auto [q_int, off_int] = run(2.0);
  EXPECT_NEAR(q_int, 0.3, 1e-3);
  EXPECT_NEAR(off_int, sag, 1e-3);
}

TEST(JointReference, OffsetIsBoundedWhenTheJointIsBlocked) {
  ik::JointReferenceOptions o;
  o.integral_gain = 5.0;
  o.max_offset = 0.1;
  ik::JointReference r(1, kLower, kUpper, o);
  const double q0 = 0.0, goal = 0.5, blocked = 0.0;
  r.reset(&q0);
  for (int k = 0; k < 2000; ++k) r.update(&goal, &blocked, 0.005);
  EXPECT_NEAR(r.offset()[0], 0.1, 1e-12);
  EXPECT_NEAR(r.command()[0], 0.6, 1e-12);
  const double nan = std::nan("");
  r.update(&goal, &nan, 0.005);  // a bad encoder sample changes nothing
  EXPECT_NEAR(r.offset()[0], 0.1, 1e-12);
  EXPECT_TRUE(std::isfinite(r.command()[0]));
}

TEST(JointReference, RejectsAnUnsupportedJointCount) {
  try {
    ik::JointReference r(0, kLower, kUpper);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "JointReference: 0 joints, expected 1 to 8");
  }
}
