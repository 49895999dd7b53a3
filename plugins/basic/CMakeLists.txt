# General-purpose nodes (signals, PID, a 1-D plant, metrics, gain).
amflow_add_plugin(basic SOURCES src/basic_nodes.cpp)
