#pragma once
/// @file
/// The base law shared by the IK baseline and the MPC's fallback: where to put the base so the
/// arm reaches the EE target in its nominal posture, and a saturated
/// position + attitude PD that flies it there. Plain classes, no engine code.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "amflow/msgs/base_state.hpp"

namespace amflow::control {

/// A level base pose: position and yaw (roll = pitch = 0).
struct LevelPose {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< base origin in world, m
  double yaw = 0.0;                                    ///< rad
};

/// The level base pose from which an arm whose EE sits at `base_T_ee0` (base
/// frame, e.g. the FK at the nominal posture q0) reaches the EE target
/// (p_ee_des, R_ee_des) in world: yaw = yaw of R_ee_des * R_ee0^T (the EE
/// reference's heading), p = p_ee_des - Rz(yaw) * p_ee0. The EE then reaches
/// p_ee_des exactly; its orientation equals R_ee_des up to the roll/pitch a
/// level base cannot give.
LevelPose base_target_for_ee(const Eigen::Isometry3d& base_T_ee0, const Eigen::Vector3d& p_ee_des,
                             const Eigen::Matrix3d& R_ee_des);

/// Parameters of BasePd. Gains are per unit mass / inertia (they set the
/// closed-loop natural frequency whatever the vehicle).
struct BasePdParams {
  double mass = 3.9;                           ///< kg
  Eigen::Vector3d inertia{0.055, 0.29, 0.30};  ///< principal, body frame, kg m^2
  double kp_position = 9.0;                    ///< 1/s^2
  double kd_position = 5.4;                    ///< 1/s
  double kp_attitude = 100.0;                  ///< 1/s^2
  double kd_attitude = 16.0;                   ///< 1/s
  double max_force = 15.0;                     ///< |f| limit, N (gravity excluded)
  double max_torque = 3.0;                     ///< |tau| limit, N m
};

/// Output of BasePd::compute.
struct BaseWrench {
  Eigen::Vector3d f = Eigen::Vector3d::Zero();    ///< world, N, gravity excluded (v' = f/m)
  Eigen::Vector3d tau = Eigen::Vector3d::Zero();  ///< body, N m
  Eigen::Vector3d attitude_error = Eigen::Vector3d::Zero();  ///< e_R, body, rad
  bool force_saturated = false;
  bool torque_saturated = false;
};

/// f = m (kp e_p + kd e_v) (world), tau = I (kp_att e_R - kd_att omega)
/// (body), with e_p = p_des - p, e_v = v_des - v and e_R = log(R^T R_des) the
/// body-frame rotation vector from the current attitude to the level target
/// Rz(yaw_des). Each is scaled down (direction kept) to its norm limit.
/// @note real-time safe.
class BasePd {
 public:
  explicit BasePd(const BasePdParams& p = {}) : p_(p) {}
  const BasePdParams& params() const { return p_; }
  BaseWrench compute(const msgs::BaseState& s, const Eigen::Vector3d& p_des,
                     const Eigen::Vector3d& v_des, double yaw_des) const;

 private:
  BasePdParams p_;
};

}  // namespace amflow::control
