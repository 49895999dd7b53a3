// The ros_bridge plugin: live ROS 1 topics in and out (ros_nodes.hpp).
#include "amflow/plugin.hpp"
#include "ros_nodes.hpp"

AMFLOW_PLUGIN(ros_bridge, "0.1.0",
              amflow::node_type<amflow::ros_bridge::RosSource>("ros_source"),
              amflow::node_type<amflow::ros_bridge::RosSink>("ros_sink"));
