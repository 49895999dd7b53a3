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
  template <class L>
  static void layout(L& l) {
    l("stamp", &Pose::stamp);
    l("position", &Pose::position);
    l("orientation", &Pose::orientation);
  }
  template <class V>
  void visit(V& v) const {
    v("position", position);
    v("orientation", orientation);
  }
};

}  // namespace amflow::msgs
