#pragma once
#include <vector>

#include "amflow/message.hpp"

namespace amflow::msgs {

/// The whole-body controller's output, the paper's u = [f, tau, q_ref].
///
/// The model the MPC uses is v' = f / m: `f` is the net force the vehicle
/// should feel *besides gravity*, so whoever allocates it to rotors adds the
/// gravity compensation m g. Guarded: a non-finite value is never delivered.
struct WholeBodyCommand {
  static constexpr std::string_view kTypeName = "amflow.msgs.WholeBodyCommand";
  static constexpr bool kGuardFinite = true;
  Time stamp;
  Eigen::Vector3d f = Eigen::Vector3d::Zero();    ///< force in world frame, N (gravity excluded)
  Eigen::Vector3d tau = Eigen::Vector3d::Zero();  ///< torque in body frame, N m
  std::vector<double> q_ref;                      ///< arm joint references, rad
  double gripper_width = 0.0;                     ///< commanded gripper opening, m
  template <class F>
  static constexpr void fields(F& f) {
    f("stamp", &WholeBodyCommand::stamp, {.unit = "s", .record = Record::kNo});
    f("f", &WholeBodyCommand::f, {.unit = "N", .frame = "world"});
    f("tau", &WholeBodyCommand::tau, {.unit = "N m", .frame = "body"});
    f("q_ref", &WholeBodyCommand::q_ref, {.unit = "rad"});
    f("gripper_width", &WholeBodyCommand::gripper_width, {.unit = "m"});
  }
};

}  // namespace amflow::msgs
