#pragma once
// What the simulator accepts as a whole-body command: finite, and within the
// actuator limits (sim.bad_commands counts the rest, and the simulator keeps
// flying the last good command), so that a fault campaign can report "no
// non-finite or out-of-bound command" from the embodiment's side.
#include <cmath>
#include <vector>

#include "amflow/msgs/whole_body_command.hpp"

namespace amflow::sim {

/// Bounds of an acceptable command.
struct CommandBounds {
  double max_force = 45.0;               ///< |f|, N, gravity excluded
  double max_torque = 10.0;              ///< |tau|, N m
  std::vector<double> q_lower, q_upper;  ///< per joint, rad, margin included
  double max_gripper = 0.2;              ///< m
};

/// nullptr if `c` is acceptable, else what is wrong with it.
inline const char* command_problem(const msgs::WholeBodyCommand& c, const CommandBounds& b) {
  if (!c.f.allFinite() || !c.tau.allFinite() || !std::isfinite(c.gripper_width))
    return "non-finite force, torque or gripper width";
  for (double q : c.q_ref)
    if (!std::isfinite(q)) return "non-finite joint reference";
  if (c.f.norm() > b.max_force) return "force beyond max_command_force";
  if (c.tau.norm() > b.max_torque) return "torque beyond max_command_torque";
  if (c.q_ref.size() != b.q_lower.size()) return "joint reference of the wrong size";
  for (std::size_t i = 0; i < c.q_ref.size(); ++i)
    if (c.q_ref[i] < b.q_lower[i] || c.q_ref[i] > b.q_upper[i])
      return "joint reference beyond the joint limits";
  if (c.gripper_width < 0.0 || c.gripper_width > b.max_gripper)
    return "gripper width out of [0, max]";
  return nullptr;
}

}  // namespace amflow::sim
