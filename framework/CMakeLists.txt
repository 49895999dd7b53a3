# The engine: pipelines, plugin loading, executors, run records.

add_library(amflow_framework STATIC
  src/diagnostics.cpp
  src/yaml_tree.cpp
  src/pipeline.cpp
  src/pipeline_layers.cpp
  src/pipeline_schema.cpp
  src/graph.cpp
  src/graph_params.cpp
  src/graph_order.cpp
  src/graph_output.cpp
  src/plugin_registry.cpp
  src/engine.cpp
  src/node_context.cpp
  src/stepping.cpp
  src/sim_executor.cpp
  src/realtime_executor.cpp
  src/run_record.cpp
  src/ports_impl.cpp
  src/recorder.cpp
  src/run_dir.cpp
  src/stats.cpp
  src/compare.cpp)
add_library(amflow::framework ALIAS amflow_framework)
target_include_directories(amflow_framework PUBLIC include)
target_link_libraries(amflow_framework
  PUBLIC amflow::sdk yaml-cpp Threads::Threads
  PRIVATE Boost::headers SQLite::SQLite3 nlohmann_json::nlohmann_json ${CMAKE_DL_LIBS})
# No AMFLOW_SOURCE_DIR: an installed engine never looks into the source tree.
target_compile_definitions(amflow_framework PRIVATE
  BOOST_DLL_USE_STD_FS
  AMFLOW_BUILD_PLUGIN_DIR="${AMFLOW_PLUGIN_OUTPUT_DIR}")

add_executable(amflow cli/main.cpp)
target_link_libraries(amflow PRIVATE amflow_framework CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_definitions(amflow PRIVATE AMFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
install(PROGRAMS ${PROJECT_SOURCE_DIR}/share/report.py ${PROJECT_SOURCE_DIR}/share/paper_table.py
  DESTINATION ${AMFLOW_DATA_INSTALL_DIR})
install(TARGETS amflow RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
