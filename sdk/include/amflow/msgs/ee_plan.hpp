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
  template <class F>
  static constexpr void fields(F& f) {
    f("t", &EeWaypoint::t, {.unit = "s", .record = Record::kNo});
    f("position", &EeWaypoint::position, {.unit = "m", .frame = "world"});
    f("orientation", &EeWaypoint::orientation, {.unit = "1", .frame = "world_R_ee"});
    f("gripper_width", &EeWaypoint::gripper_width, {.unit = "m"});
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
  template <class F>
  static constexpr void fields(F& f) {
    f("stamp", &EePlan::stamp, {.unit = "s", .record = Record::kNo});
    f("waypoints", &EePlan::waypoints, {.record = Record::kElements});
  }
};

}  // namespace amflow::msgs
