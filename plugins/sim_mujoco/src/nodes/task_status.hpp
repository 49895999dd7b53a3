#pragma once
// The TaskStatus both simulator nodes publish: the same geometry (the hole
// of the seed's layout, the stick tip), whichever body holds the stick.
#include "amflow/msgs/task_status.hpp"
#include "amflow/time.hpp"

namespace amflow::sim {

/// Sim: anything with task() (a task::InsertionDetector-like geometry),
/// stick_tip() and layout() — Simulator and HandheldSimulator.
template <class Sim>
void fill_task_status(Sim& sim, Time stamp, msgs::TaskStatus& t) {
  const Eigen::Vector3d tip = sim.stick_tip();
  t.stamp = stamp;
  t.success = sim.task().success();
  t.progress = sim.task().depth(tip);
  t.lateral_error = sim.task().radial(tip);
  t.target_position = sim.layout().hole_center;
  t.target_orientation = sim.layout().hole_orientation();
  t.tool_tip = tip;
}

}  // namespace amflow::sim
