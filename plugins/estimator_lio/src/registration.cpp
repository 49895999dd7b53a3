#include "amflow/lio/registration.hpp"

namespace amflow::lio {

RegistrationResult register_scan(const VoxelMap& map, const std::vector<Eigen::Vector3f>& scan,
                                 const Eigen::Isometry3d& initial, const MatchOptions& o,
                                 double prior_position_std, double prior_rotation_std) {
  // The scan frame plays the IMU's and the LiDAR's (identity extrinsic); the
  // other state entries are untouched by the residuals and have no variance.
  State x;
  x.R = initial.linear();
  x.p = initial.translation();
  Covariance P = Covariance::Zero();
  P.block<3, 3>(idx::kRot, idx::kRot)
      .diagonal()
      .setConstant(prior_rotation_std * prior_rotation_std);
  P.block<3, 3>(idx::kPos, idx::kPos)
      .diagonal()
      .setConstant(prior_position_std * prior_position_std);
  MatchOptions mo = o;
  mo.estimate_extrinsic = false;
  RegistrationResult r;
  r.summary = iekf_update(x, P, scan, map, mo);
  r.map_T_scan.linear() = x.R;
  r.map_T_scan.translation() = x.p;
  return r;
}

}  // namespace amflow::lio
