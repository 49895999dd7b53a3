#include "amflow/wbmpc/fallback.hpp"

#include <cmath>

namespace amflow::wbmpc {

FallbackControl fallback_control(const control::BasePd& pd, const StateVector& x,
                                 const StageReference& ref, const Eigen::Isometry3d& base_T_ee_hold,
                                 const Eigen::Matrix<double, kNq, 1>& q_hold,
                                 const control::LevelPose& hold, double max_reference_distance) {
  FallbackControl out;
  out.target = hold;
  if (ref.ee_position.allFinite() && ref.ee_rotation.allFinite()) {
    const control::LevelPose t =
        control::base_target_for_ee(base_T_ee_hold, ref.ee_position, ref.ee_rotation);
    // A target far from the base is a plan the vehicle cannot reach at once
    // (or garbage): flying to it at the force limit is what excites the
    // oscillation; hold instead.
    if (t.position.allFinite() && std::isfinite(t.yaw) &&
        (t.position - x.segment<3>(kIdxP)).norm() <= max_reference_distance) {
      out.target = t;
      out.reference_used = true;
    }
  }
  msgs::BaseState s;
  s.p = x.segment<3>(kIdxP);
  s.v = x.segment<3>(kIdxV);
  s.eta = x.segment<3>(kIdxEta);
  s.omega = x.segment<3>(kIdxOmega);
  const control::BaseWrench w =
      pd.compute(s, out.target.position, Eigen::Vector3d::Zero(), out.target.yaw);
  out.u.segment<3>(kIdxF) = w.f.allFinite() ? w.f : Eigen::Vector3d::Zero();
  out.u.segment<3>(kIdxTau) = w.tau.allFinite() ? w.tau : Eigen::Vector3d::Zero();
  out.u.segment<kNq>(kIdxQref) = q_hold;
  return out;
}

}  // namespace amflow::wbmpc
