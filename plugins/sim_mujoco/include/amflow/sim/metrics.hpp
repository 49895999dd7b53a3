#pragma once
/// @file
/// The task metrics live in amflow::task (plugins/common_task), shared with
/// the task_peg plugin's evaluation node; the simulator uses them here.
#include "amflow/task/metrics.hpp"

namespace amflow::sim {
using task::InsertionDetector;
using task::TaskMetrics;
}  // namespace amflow::sim
