// The ros_bridge plugin: its node types, each in its own files. Live ROS 1
// topics in and out (ros_nodes.hpp), a bag replayed (bag_player.hpp); and
// the `bag` sink, a run recorded as a bag (bag_sink.hpp: `amflow run --bag`).
#include "amflow/plugin.hpp"

#include "amflow/sink.hpp"
#include "bag_player.hpp"
#include "bag_sink.hpp"
#include "ros_nodes.hpp"

AMFLOW_PLUGIN(ros_bridge, "0.1.0", amflow::node_type<amflow::ros_bridge::RosSource>("ros_source"),
              amflow::node_type<amflow::ros_bridge::RosSink>("ros_sink"),
              amflow::node_type<amflow::ros_bridge::BagPlayer>("bag_player"));
AMFLOW_PLUGIN_SINKS(amflow::sink<amflow::ros_bridge::BagSink>("bag"));
