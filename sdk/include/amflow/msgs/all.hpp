#pragma once
/// @file
/// All standard messages.
#include "amflow/msgs/base_state.hpp"
#include "amflow/msgs/ee_plan.hpp"
#include "amflow/msgs/image.hpp"
#include "amflow/msgs/imu.hpp"
#include "amflow/msgs/joint_state.hpp"
#include "amflow/msgs/point_cloud.hpp"
#include "amflow/msgs/pose.hpp"
#include "amflow/msgs/scalar.hpp"
#include "amflow/msgs/task_status.hpp"
#include "amflow/msgs/whole_body_command.hpp"
