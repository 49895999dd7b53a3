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
  template <class L>
  static void layout(L& l) {
    l("stamp", &TaskStatus::stamp);
    l("success", &TaskStatus::success);
    l("progress", &TaskStatus::progress);
    l("lateral_error", &TaskStatus::lateral_error);
    l("target_position", &TaskStatus::target_position);
    l("target_orientation", &TaskStatus::target_orientation);
    l("tool_tip", &TaskStatus::tool_tip);
  }
  template <class V>
  void visit(V& v) const {
    v("success", success);
    v("progress", progress);
    v("lateral_error", lateral_error);
    v("target_position", target_position);
    v("target_orientation", target_orientation);
    v("tool_tip", tool_tip);
  }
};

}  // namespace amflow::msgs
