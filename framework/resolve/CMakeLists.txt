# resolve: plugins loaded and checked, every node typed, every edge and fault resolved.
add_library(amflow_resolve STATIC
  src/plugin_registry.cpp
  src/plugin_index.cpp
  src/commands.cpp
  src/sinks.cpp
  src/graph.cpp
  src/graph_params.cpp
  src/graph_order.cpp
  src/graph_output.cpp
  src/graph_faults.cpp
  src/fault_values.cpp)
target_include_directories(amflow_resolve PUBLIC include)
target_link_libraries(amflow_resolve PUBLIC amflow_load PRIVATE Boost::headers
  nlohmann_json::nlohmann_json ${CMAKE_DL_LIBS})
target_compile_definitions(amflow_resolve PRIVATE BOOST_DLL_USE_STD_FS)
