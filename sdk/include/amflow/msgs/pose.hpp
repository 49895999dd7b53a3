#pragma once
#include "amflow/message.hpp"

namespace amflow::msgs {

/// A rigid pose of a child frame in a parent frame (the port's doc names
/// both; world is z-up ENU unless stated).
struct Pose {
  static constexpr std::string_view kTypeName = "amflow.msgs.Pose";
  Time stamp;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();               ///< m
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  ///< parent_R_child
  template <class F>
  static constexpr void fields(F& f) {
    f("stamp", &Pose::stamp, {.unit = "s", .record = Record::kNo});
    f("position", &Pose::position, {.unit = "m", .frame = "parent"});
    f("orientation", &Pose::orientation, {.unit = "1", .frame = "parent_R_child"});
  }
};

}  // namespace amflow::msgs
