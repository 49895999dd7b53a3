// The MPC's QP-failure fallback law against BasePd and base_target_for_ee
// computed directly, and its hold when the reference is unusable.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "amflow/arm/arm_description.hpp"
#include "amflow/math/rotation.hpp"
#include "amflow/wbmpc/fallback.hpp"

using namespace amflow;
using namespace amflow::wbmpc;

namespace {
struct Vehicle {
  control::BasePd pd;
  Eigen::Matrix<double, kNq, 1> q_hold;
  Eigen::Isometry3d T_hold;
  StateVector x;
  Vehicle() {
    const auto& arm = arm::default_arm();
    q_hold << 0.1, 0.3, -0.5, 0.2;
    T_hold = arm::forward_kinematics(arm, q_hold.data());
    x.setZero();
    x.segment<3>(kIdxP) << 1.0, -0.5, 1.4;
    x.segment<3>(kIdxV) << 0.1, 0.0, -0.05;
    x.segment<3>(kIdxEta) << 0.05, -0.08, 0.3;
    x.segment<3>(kIdxOmega) << 0.1, 0.2, -0.1;
    x.segment<kNq>(kIdxQ) = q_hold;
  }
  msgs::BaseState state() const {
    msgs::BaseState s;
    s.p = x.segment<3>(kIdxP);
    s.v = x.segment<3>(kIdxV);
    s.eta = x.segment<3>(kIdxEta);
    s.omega = x.segment<3>(kIdxOmega);
    return s;
  }
};
}  // namespace

TEST(Fallback, IsBasePdTowardWhereTheHeldArmReachesTheReference) {
  Vehicle t;
  StageReference ref;
  // An EE reference the held arm reaches from a base 10 cm away, yaw 0.4.
  const Eigen::Matrix3d Rb(Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()));
  const Eigen::Vector3d pb = t.x.segment<3>(kIdxP) + Eigen::Vector3d(0.06, -0.08, 0.0);
  ref.ee_position = pb + Rb * t.T_hold.translation();
  ref.ee_rotation = Rb * t.T_hold.linear();
  const FallbackControl fb =
      fallback_control(t.pd, t.x, ref, t.T_hold, t.q_hold, {t.x.segment<3>(kIdxP), 0.0}, 0.5);
  ASSERT_TRUE(fb.reference_used);
  // The target: the base pose constructed above, independently of base_target_for_ee.
  EXPECT_LT((fb.target.position - pb).norm(), 1e-12);
  EXPECT_NEAR(fb.target.yaw, 0.4, 1e-12);
  const control::BaseWrench w = t.pd.compute(t.state(), pb, Eigen::Vector3d::Zero(), 0.4);
  EXPECT_LT((fb.u.segment<3>(kIdxF) - w.f).norm(), 1e-12);
  EXPECT_LT((fb.u.segment<3>(kIdxTau) - w.tau).norm(), 1e-12);
  EXPECT_EQ(Eigen::Vector4d(fb.u.segment<kNq>(kIdxQref)), Eigen::Vector4d(t.q_hold));
  // By hand: f = m (kp e_p - kd v) unsaturated (|f| < 15 N).
  const Eigen::Vector3d f =
      3.9 * (9.0 * (pb - t.x.segment<3>(kIdxP)) - 5.4 * t.x.segment<3>(kIdxV));
  EXPECT_LT((fb.u.segment<3>(kIdxF) - f).norm(), 1e-12);
}

TEST(Fallback, HoldsWhenTheReferenceIsFarOrNotFinite) {
  Vehicle t;
  const control::LevelPose hold{{1.0, -0.5, 1.5}, 0.1};
  StageReference far;
  far.ee_position = t.x.segment<3>(kIdxP) + Eigen::Vector3d(3.0, 0, 0);
  StageReference nan = far;
  nan.ee_position.x() = std::numeric_limits<double>::quiet_NaN();
  for (const StageReference& ref : {far, nan}) {
    const FallbackControl fb = fallback_control(t.pd, t.x, ref, t.T_hold, t.q_hold, hold, 0.5);
    EXPECT_FALSE(fb.reference_used);
    const control::BaseWrench w =
        t.pd.compute(t.state(), hold.position, Eigen::Vector3d::Zero(), 0.1);
    EXPECT_LT((fb.u.segment<3>(kIdxF) - w.f).norm(), 1e-12);
    EXPECT_LT((fb.u.segment<3>(kIdxTau) - w.tau).norm(), 1e-12);
    EXPECT_TRUE(fb.u.allFinite());
  }
}

TEST(Fallback, IsBoundedByThePdLimits) {
  Vehicle t;
  t.x.segment<3>(kIdxV) << 30, -20, 10;  // far off: both saturate
  t.x.segment<3>(kIdxOmega) << 40, 0, 0;
  StageReference ref;
  ref.ee_position = t.x.segment<3>(kIdxP);
  const FallbackControl fb =
      fallback_control(t.pd, t.x, ref, t.T_hold, t.q_hold, {t.x.segment<3>(kIdxP), 0.0}, 0.5);
  EXPECT_NEAR(fb.u.segment<3>(kIdxF).norm(), 15.0, 1e-9);
  EXPECT_NEAR(fb.u.segment<3>(kIdxTau).norm(), 3.0, 1e-9);
}
