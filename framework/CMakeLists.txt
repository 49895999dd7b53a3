# The engine: pipelines, plugin loading, executors, run records.

# The build's identity (version, commit, dirty flag, compiler, build type),
# written at build time, not configure time: a commit or an edit since the
# last cmake run is seen. The file is rewritten only when its text changes.
find_package(Git QUIET)
set(AMFLOW_BUILD_INFO_CPP ${CMAKE_CURRENT_BINARY_DIR}/generated/build_info.cpp)
add_custom_target(amflow_build_info
  COMMAND ${CMAKE_COMMAND}
    -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
    -DOUTPUT=${AMFLOW_BUILD_INFO_CPP}
    -DTEMPLATE=${PROJECT_SOURCE_DIR}/cmake/build_info.cpp.in
    -DVERSION=${amflow_VERSION}
    "-DCOMPILER=${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}"
    -DBUILD_TYPE=$<CONFIG>
    -DGIT_EXECUTABLE=${GIT_EXECUTABLE}
    -P ${PROJECT_SOURCE_DIR}/cmake/amflow_build_info.cmake
  BYPRODUCTS ${AMFLOW_BUILD_INFO_CPP}
  VERBATIM)

add_library(amflow_framework STATIC
  src/diagnostics.cpp
  src/yaml_tree.cpp
  src/pipeline.cpp
  src/pipeline_layers.cpp
  src/pipeline_schema.cpp
  src/pipeline_faults.cpp
  src/graph.cpp
  src/graph_params.cpp
  src/graph_order.cpp
  src/graph_output.cpp
  src/graph_faults.cpp
  src/plugin_registry.cpp
  src/engine.cpp
  src/node_context.cpp
  src/stepping.cpp
  src/sim_executor.cpp
  src/realtime_executor.cpp
  src/run_record.cpp
  src/ports_impl.cpp
  src/fault_values.cpp
  src/fault_injection.cpp
  src/recorder.cpp
  src/run_dir.cpp
  src/run_db.cpp
  src/tum_export.cpp
  src/video.cpp
  src/bag_recorder.cpp
  src/stats.cpp
  src/compare.cpp
  src/compare_exec.cpp
  src/compare_slurm.cpp
  src/compare_report.cpp
  src/commands.cpp
  src/provenance.cpp
  ${AMFLOW_BUILD_INFO_CPP})
add_dependencies(amflow_framework amflow_build_info)
add_library(amflow::framework ALIAS amflow_framework)
target_include_directories(amflow_framework PUBLIC include)
target_link_libraries(amflow_framework
  PUBLIC amflow::sdk yaml-cpp Threads::Threads
    nlohmann_json::nlohmann_json  # provenance.hpp returns nlohmann::ordered_json
  PRIVATE Boost::headers SQLite::SQLite3 OpenSSL::Crypto ${CMAKE_DL_LIBS})
# No build or source folder is compiled in: plugins and data are found
# relative to the executable (<exe>/../lib/amflow/plugins, <exe>/../share/amflow),
# and the build tree mirrors that layout.
target_compile_definitions(amflow_framework PRIVATE BOOST_DLL_USE_STD_FS)
# `amflow run --bag` streams ros_bridge's plain structs (its ROS-free headers
# types.hpp, wire.hpp and amflow_adapter.hpp) to the bag writer process, so
# the framework builds without ROS; plugins/ros_bridge tells this file that
# the writer is built (AMFLOW_BAG_WRITER_BUILT).
set_source_files_properties(src/bag_recorder.cpp PROPERTIES
  INCLUDE_DIRECTORIES ${PROJECT_SOURCE_DIR}/plugins/ros_bridge/include)

# The fuzz build (fuzz/) needs the library only.
if(AMFLOW_FUZZ)
  return()
endif()

# The episode video's writer (`amflow run --video`): a process of its own that
# composes and encodes the frames amflow streams to it with OpenCV's
# VideoWriter (src/video_protocol.hpp says why OpenCV stays out of amflow's
# process). Debian's per-module -dev packages (core, imgproc, videoio) ship
# headers and libraries but no CMake package (that is libopencv-dev, with
# every module).
find_path(AMFLOW_OPENCV_INCLUDE_DIR opencv2/videoio.hpp PATH_SUFFIXES opencv4 REQUIRED)
foreach(m core imgproc videoio)
  find_library(AMFLOW_OPENCV_${m} opencv_${m} REQUIRED)
endforeach()
set(AMFLOW_OPENCV_LIBRARIES ${AMFLOW_OPENCV_videoio} ${AMFLOW_OPENCV_imgproc} ${AMFLOW_OPENCV_core}
  CACHE INTERNAL "")
add_executable(amflow_video_writer video/amflow_video_writer.cpp)
target_include_directories(amflow_video_writer SYSTEM PRIVATE ${AMFLOW_OPENCV_INCLUDE_DIR})
target_link_libraries(amflow_video_writer PRIVATE nlohmann_json::nlohmann_json
  ${AMFLOW_OPENCV_LIBRARIES})
set_target_properties(amflow_video_writer PROPERTIES OUTPUT_NAME amflow-video-writer
  RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib/amflow)
install(TARGETS amflow_video_writer RUNTIME DESTINATION ${CMAKE_INSTALL_LIBDIR}/amflow)

add_executable(amflow cli/main.cpp)
target_link_libraries(amflow PRIVATE amflow_framework CLI11::CLI11 nlohmann_json::nlohmann_json)
add_dependencies(amflow amflow_video_writer)
# The scripts the CLI runs, in build/share/amflow as in <prefix>/share/amflow
# (copied again whenever they change).
set(AMFLOW_SCRIPTS report.py paper_table.py tum_ate.py)
foreach(f IN LISTS AMFLOW_SCRIPTS)
  configure_file(${PROJECT_SOURCE_DIR}/share/${f} ${CMAKE_BINARY_DIR}/${AMFLOW_DATA_INSTALL_DIR}/${f}
    COPYONLY)
  install(PROGRAMS ${PROJECT_SOURCE_DIR}/share/${f} DESTINATION ${AMFLOW_DATA_INSTALL_DIR})
endforeach()
install(TARGETS amflow RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
