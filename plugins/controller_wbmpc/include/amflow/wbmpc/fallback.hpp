#pragma once
/// @file
/// What the MPC node flies while its QP fails: the IK baseline's saturated
/// position + attitude PD (amflow::control::BasePd) toward the base pose
/// from which the held arm reaches the MPC's current EE reference.

#include <Eigen/Geometry>

#include "amflow/control/base_pd.hpp"
#include "amflow/wbmpc/model.hpp"
#include "amflow/wbmpc/whole_body_mpc.hpp"

namespace amflow::wbmpc {

/// Result of fallback_control().
struct FallbackControl {
  ControlVector u = ControlVector::Zero();  ///< [f (world, gravity excluded), tau (body), q_ref]
  bool reference_used = false;  ///< false: the reference was unusable, the base holds `hold`
  control::LevelPose target;    ///< the base pose flown to
};

/// u = [BasePd(x, target), q_hold]: target = base_target_for_ee(base_T_ee_hold,
/// ref.ee_position, ref.ee_rotation) when the reference is finite and that
/// target lies within max_reference_distance (m) of the base, else `hold`
/// (the base pose when the fallback began). The arm is held at q_hold
/// (base_T_ee_hold is its FK), the base's velocity target is 0. x must be
/// finite; the result is finite and within pd's norm limits.
/// @note real-time safe.
FallbackControl fallback_control(const control::BasePd& pd, const StateVector& x,
                                 const StageReference& ref, const Eigen::Isometry3d& base_T_ee_hold,
                                 const Eigen::Matrix<double, kNq, 1>& q_hold,
                                 const control::LevelPose& hold, double max_reference_distance);

}  // namespace amflow::wbmpc
