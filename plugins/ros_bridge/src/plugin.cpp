// The ros_bridge plugin: its node types. Each lives in its own files.
#include "amflow/plugin.hpp"

#include "bag_player.hpp"

AMFLOW_PLUGIN(ros_bridge, "0.1.0", amflow::node_type<amflow::ros_bridge::BagPlayer>("bag_player"));
