// The per-step work of ik_controller (plan sampling, base target, base PD,
// DLS IK, joint reference) must not touch the heap. This binary replaces the global operator
// new to count allocations inside a window.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>

#include "amflow/arm/arm_description.hpp"
#include "amflow/math/plan_sampling.hpp"
#include "base_pd.hpp"
#include "dls_ik.hpp"
#include "joint_reference.hpp"

namespace {
std::atomic<long> g_allocations{0};
std::atomic<bool> g_counting{false};
void* counted(std::size_t n) {
  if (g_counting.load()) g_allocations.fetch_add(1);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void* counted_aligned(std::size_t n, std::align_val_t al) {
  if (g_counting.load()) g_allocations.fetch_add(1);
  const auto a = static_cast<std::size_t>(al);
  if (void* p = std::aligned_alloc(a, (std::max<std::size_t>(n, 1) + a - 1) / a * a)) return p;
  throw std::bad_alloc();
}
}  // namespace

void* operator new(std::size_t n) { return counted(n); }
void* operator new[](std::size_t n) { return counted(n); }
void* operator new(std::size_t n, std::align_val_t a) { return counted_aligned(n, a); }
void* operator new[](std::size_t n, std::align_val_t a) { return counted_aligned(n, a); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

using namespace amflow;

TEST(IkRealTime, ControlStepDoesNotAllocate) {
  const arm::ArmDescription& a = arm::default_arm();
  const ik::DlsIk solver(a, a.q_nominal);
  const ik::BasePd pd;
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
  g_counting = true;
  {
    auto* probe = new int(3);
    delete probe;
  }
  g_counting = false;
  ASSERT_EQ(g_allocations.load(), 1);
  g_allocations = 0;

  g_counting = true;
  double sink = 0;
  for (int k = 0; k < 50; ++k) {
    const auto tgt = math::sample_plan(plan, Time::from_seconds(0.013 * k));
    const Eigen::Matrix3d R = tgt.orientation.toRotationMatrix();
    const ik::LevelPose b = ik::base_target_for_ee(T0, tgt.position, R);
    const ik::BaseWrench w = pd.compute(s, b.position, Eigen::Vector3d::Zero(), b.yaw);
    const ik::DlsIkResult r = solver.solve(s.p, s.eta, tgt.position, R, q.data());
    joint_ref.update(q.data(), a.q_nominal.data(), 0.005);
    sink += w.f.x() + r.position_error + joint_ref.command()[0];
  }
  g_counting = false;
  EXPECT_EQ(g_allocations.load(), 0);
  EXPECT_TRUE(std::isfinite(sink));
}
