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
  /// The goal position each servo is holding, as a servo bus reports it
  /// (Dynamixel's Goal Position); empty if not reported. Under load a
  /// position servo settles off its goal, so position - reference is its
  /// steady offset at rest.
  std::vector<double> reference;
  template <class F>
  static constexpr void fields(F& f) {
    f("stamp", &JointState::stamp, {.unit = "s", .record = Record::kNo});
    f("position", &JointState::position, {.unit = "rad|m"});
    f("velocity", &JointState::velocity, {.unit = "rad/s|m/s"});
    f("reference", &JointState::reference, {.unit = "rad|m"});
  }
};

}  // namespace amflow::msgs
