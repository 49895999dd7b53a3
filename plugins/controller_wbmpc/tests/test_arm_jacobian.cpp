// Analytic whole-body FK Jacobians against central finite differences of the
// existing (independent) amflow::arm::whole_body_fk.
#include <gtest/gtest.h>

#include <random>

#include "amflow/arm/arm_jacobian.hpp"
#include "amflow/math/rotation.hpp"

namespace {

using amflow::arm::default_arm;
using amflow::arm::whole_body_fk;
using Vec10 = Eigen::Matrix<double, 10, 1>;

Eigen::Isometry3d fk_of(const Vec10& z) {
  const double q[4] = {z(6), z(7), z(8), z(9)};
  return whole_body_fk(default_arm(), z.segment<3>(0), z.segment<3>(3), q);
}

std::vector<Vec10> sample_configurations() {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> pos(-2.0, 2.0), ang(-0.6, 0.6), yaw(-3.0, 3.0);
  std::vector<Vec10> zs;
  for (int s = 0; s < 20; ++s) {
    Vec10 z;
    z << pos(rng), pos(rng), pos(rng), ang(rng), ang(rng), yaw(rng), ang(rng), ang(rng),
        2 * ang(rng), ang(rng);
    zs.push_back(z);
  }
  return zs;
}

TEST(ArmJacobian, PoseMatchesWholeBodyFk) {
  const amflow::arm::WholeBodyKinematics kin(default_arm());
  amflow::arm::WholeBodyFkDerivatives d;
  for (const Vec10& z : sample_configurations()) {
    kin.evaluate(z.segment<3>(0), z.segment<3>(3), z.data() + 6, &d);
    const Eigen::Isometry3d T = fk_of(z);
    EXPECT_LT((d.position - T.translation()).norm(), 1e-12);
    EXPECT_LT((d.rotation - T.linear()).norm(), 1e-12);
  }
}

TEST(ArmJacobian, PositionAndRotationJacobiansMatchCentralDifferences) {
  const amflow::arm::WholeBodyKinematics kin(default_arm());
  amflow::arm::WholeBodyFkDerivatives d;
  const double h = 1e-6;
  for (const Vec10& z : sample_configurations()) {
    kin.evaluate(z.segment<3>(0), z.segment<3>(3), z.data() + 6, &d);
    ASSERT_EQ(d.d_position.cols(), 10);
    for (int c = 0; c < 10; ++c) {
      Vec10 zp = z, zm = z;
      zp(c) += h;
      zm(c) -= h;
      const Eigen::Isometry3d Tp = fk_of(zp), Tm = fk_of(zm);
      const Eigen::Vector3d dp = (Tp.translation() - Tm.translation()) / (2 * h);
      // World-frame angular rate: Tp.R = exp([w 2h]x) Tm.R.
      const Eigen::Vector3d dw =
          amflow::math::so3_log(Tp.linear() * Tm.linear().transpose()) / (2 * h);
      EXPECT_LT((d.d_position.col(c) - dp).norm(), 1e-7) << "column " << c;
      EXPECT_LT((d.d_rotation.col(c) - dw).norm(), 1e-7) << "column " << c;
    }
  }
}

TEST(ArmJacobian, OrientationResidualJacobianMatchesCentralDifferences) {
  const amflow::arm::WholeBodyKinematics kin(default_arm());
  amflow::arm::WholeBodyFkDerivatives d;
  const Eigen::Matrix3d R_des = amflow::math::euler_zyx_to_rotation({0.2, -0.4, 1.0});
  const double h = 1e-6;
  for (const Vec10& z : sample_configurations()) {
    kin.evaluate(z.segment<3>(0), z.segment<3>(3), z.data() + 6, &d);
    Eigen::Matrix3d D;
    const Eigen::Vector3d e = amflow::arm::orientation_residual(R_des, d.rotation, &D);
    if (e.norm() > 2.8) continue;  // log map is not smooth near pi
    const auto J = (D * d.d_rotation).eval();
    for (int c = 0; c < 10; ++c) {
      Vec10 zp = z, zm = z;
      zp(c) += h;
      zm(c) -= h;
      const Eigen::Vector3d ep = amflow::math::so3_log(R_des.transpose() * fk_of(zp).linear());
      const Eigen::Vector3d em = amflow::math::so3_log(R_des.transpose() * fk_of(zm).linear());
      EXPECT_LT((J.col(c) - (ep - em) / (2 * h)).norm(), 1e-6) << "column " << c;
    }
  }
}

TEST(ArmJacobian, OrientationResidualIsTheGeodesicAngle) {
  const Eigen::Matrix3d R_des = amflow::math::euler_zyx_to_rotation({0.1, 0.2, 0.3});
  const Eigen::Vector3d axis = Eigen::Vector3d(1, -2, 0.5).normalized();
  const Eigen::Matrix3d R = R_des * Eigen::AngleAxisd(0.7, axis).toRotationMatrix();
  const Eigen::Vector3d e = amflow::arm::orientation_residual(R_des, R);
  EXPECT_LT((e - 0.7 * axis).norm(), 1e-12);
}

TEST(ArmJacobian, RejectsTooManyJoints) {
  amflow::arm::ArmDescription arm = default_arm();
  arm.joints.resize(amflow::arm::kMaxJacobianDof + 1);
  EXPECT_THROW({ amflow::arm::WholeBodyKinematics k(arm); }, std::invalid_argument);
}

}  // namespace
