// The per-step work of ik_controller (plan sampling, base target, base PD,
// DLS IK, joint reference) must not touch the heap. Allocations are counted by
// tests/support/alloc_counter (it replaces this binary's operator new).
#include <gtest/gtest.h>

#include <cmath>

#include "alloc_counter.hpp"
#include "amflow/arm/arm_description.hpp"
#include "amflow/control/base_pd.hpp"
#include "amflow/math/plan_sampling.hpp"
#include "dls_ik.hpp"
#include "joint_reference.hpp"

using namespace amflow;

TEST(IkRealTime, ControlStepDoesNotAllocate) {
  const arm::ArmDescription& a = arm::default_arm();
  const ik::DlsIk solver(a, a.q_nominal);
  const control::BasePd pd;
  const Eigen::Isometry3d T0 = arm::forward_kinematics(a, a.q_nominal.data());
  msgs::EePlan plan;
  for (int k = 0; k < 16; ++k) {
    msgs::EeWaypoint w;
    w.t = Time::from_seconds(0.1 * k);
    w.position = Eigen::Vector3d(1.0 + 0.01 * k, 0.1, 1.4);
    plan.waypoints.push_back(w);
  }
  msgs::BaseState s;
  s.p = {0.3, 0.1, 1.5};
  s.eta = {0.02, -0.01, 0.1};
  std::vector<double> q = a.q_nominal;
  std::vector<double> lo, hi;
  for (const auto& j : a.joints) {
    lo.push_back(j.lower);
    hi.push_back(j.upper);
  }
  ik::JointReference joint_ref(a.dof(), lo.data(), hi.data());
  joint_ref.reset(q.data());
  // The counter counts at all.
  ASSERT_TRUE(amflow::test::AllocCounter::self_test());

  amflow::test::AllocCounter::on();
  double sink = 0;
  for (int k = 0; k < 50; ++k) {
    const auto tgt = math::sample_plan(plan, Time::from_seconds(0.013 * k));
    const Eigen::Matrix3d R = tgt.orientation.toRotationMatrix();
    const control::LevelPose b = control::base_target_for_ee(T0, tgt.position, R);
    const control::BaseWrench w = pd.compute(s, b.position, Eigen::Vector3d::Zero(), b.yaw);
    const ik::DlsIkResult r = solver.solve(s.p, s.eta, tgt.position, R, q.data());
    joint_ref.update(q.data(), a.q_nominal.data(), 0.005);
    sink += w.f.x() + r.position_error + joint_ref.command()[0];
  }
  amflow::test::AllocCounter::off();
  EXPECT_EQ(amflow::test::AllocCounter::count(), 0);
  EXPECT_TRUE(std::isfinite(sink));
}
