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
  template <class L>
  static void layout(L& l) {
    l("stamp", &WholeBodyCommand::stamp);
    l("f", &WholeBodyCommand::f);
    l("tau", &WholeBodyCommand::tau);
    l("q_ref", &WholeBodyCommand::q_ref);
    l("gripper_width", &WholeBodyCommand::gripper_width);
  }
  template <class V>
  void visit(V& v) const {
    v("f", f);
    v("tau", tau);
    v("q_ref", q_ref);
    v("gripper_width", gripper_width);
  }
};

}  // namespace amflow::msgs
