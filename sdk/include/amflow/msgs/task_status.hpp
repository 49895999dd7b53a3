#pragma once
#include "amflow/message.hpp"

namespace amflow::msgs {

/// Ground-truth state of a manipulation task, for evaluation and scripted
/// references only (a real robot does not have it).
struct TaskStatus {
  static constexpr std::string_view kTypeName = "amflow.msgs.TaskStatus";
  Time stamp;
  bool success = false;  ///< the task's success condition has held (latched)
  /// Task-specific progress: for peg-in-hole, how deep the stick tip is past
  /// the hole's front face, m (negative in front of it).
  double progress = 0.0;
  /// Distance of the tool tip from the target axis, m (peg-in-hole: from the
  /// hole axis).
  double lateral_error = 0.0;
  /// The task's target frame in world: for peg-in-hole the hole centre on
  /// the wall's front face, x axis pointing into the wall.
  Eigen::Vector3d target_position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond target_orientation = Eigen::Quaterniond::Identity();
  /// Tool tip (stick tip) in world, m.
  Eigen::Vector3d tool_tip = Eigen::Vector3d::Zero();
  template <class F>
  static constexpr void fields(F& f) {
    f("stamp", &TaskStatus::stamp, {.unit = "s", .record = Record::kNo});
    f("success", &TaskStatus::success, {.unit = "1"});
    f("progress", &TaskStatus::progress, {.unit = "m"});
    f("lateral_error", &TaskStatus::lateral_error, {.unit = "m"});
    f("target_position", &TaskStatus::target_position, {.unit = "m", .frame = "world"});
    f("target_orientation", &TaskStatus::target_orientation,
      {.unit = "1", .frame = "world_R_target"});
    f("tool_tip", &TaskStatus::tool_tip, {.unit = "m", .frame = "world"});
  }
};

}  // namespace amflow::msgs
