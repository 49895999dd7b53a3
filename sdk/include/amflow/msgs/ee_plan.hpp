#pragma once
#include <vector>

#include "amflow/message.hpp"

namespace amflow::msgs {

/// One end-effector target of a plan.
struct EeWaypoint {
  Time t;                                                           ///< when to be there
  Eigen::Vector3d position = Eigen::Vector3d::Zero();               ///< EE in world, m
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  ///< world_R_ee
  double gripper_width = 0.0;                                       ///< m
  template <class L>
  static void layout(L& l) {
    l("t", &EeWaypoint::t);
    l("position", &EeWaypoint::position);
    l("orientation", &EeWaypoint::orientation);
    l("gripper_width", &EeWaypoint::gripper_width);
  }
};

/// A timestamped chunk of end-effector targets (a policy's action chunk).
/// `stamp` is the observation time the chunk was computed from; waypoints are
/// strictly increasing in `t`. Consumers interpolate between waypoints and
/// hold the last one after the chunk ends. Guarded: never delivered with a
/// non-finite value.
struct EePlan {
  static constexpr std::string_view kTypeName = "amflow.msgs.EePlan";
  static constexpr bool kGuardFinite = true;
  Time stamp;
  std::vector<EeWaypoint> waypoints;
  template <class L>
  static void layout(L& l) {
    l("stamp", &EePlan::stamp);
    l("waypoints", &EePlan::waypoints);
  }
  template <class V>
  void visit(V& v) const {
    v("num_waypoints", waypoints.size());
    for (const auto& w : waypoints) {
      v("position", w.position);
      v("orientation", w.orientation);
      v("gripper_width", w.gripper_width);
    }
  }
};

}  // namespace amflow::msgs
