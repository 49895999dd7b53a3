#pragma once
#include <vector>

#include "amflow/message.hpp"

namespace amflow::msgs {

/// Joint positions and velocities of a serial arm, ordered from the base.
struct JointState {
  static constexpr std::string_view kTypeName = "amflow.msgs.JointState";
  Time stamp;
  std::vector<double> position;  ///< rad (revolute) or m (prismatic)
  std::vector<double> velocity;  ///< rad/s or m/s; empty if not measured
  template <class V>
  void visit(V& v) const {
    v("position", position);
    v("velocity", velocity);
  }
};

}  // namespace amflow::msgs
