# ros_bridge, part one: the converter library between amflow's messages and
# ROS 1 messages, and the bag helpers (docs/ros.md). Optional: built only when
# Debian's ROS 1 packages are installed (install_deps.sh's `all` set, not
# `main`); without them the library and its tests are skipped.
#
# ROS 1's generated message headers do not compile as C++20, so the library
# is C++17 and its public headers types.hpp and bag.hpp include neither ROS
# nor the SDK; amflow_adapter.hpp (C++20) maps amflow::msgs onto them.
set(AMFLOW_ROS1_HEADERS ros/time.h rosbag/bag.h sensor_msgs/PointCloud2.h nav_msgs/Odometry.h
  geometry_msgs/WrenchStamped.h tf2_msgs/TFMessage.h rosgraph_msgs/Clock.h)
set(AMFLOW_ROS1_LIBS rosbag rosbag_storage roslz4 roscpp rostime roscpp_serialization rosconsole xmlrpcpp
  cpp_common boost_system console_bridge class_loader rcpputils rcutils ament_index_cpp)
set(missing "")
foreach(h IN LISTS AMFLOW_ROS1_HEADERS)
  string(MAKE_C_IDENTIFIER "AMFLOW_ROS1_H_${h}" var)
  find_path(${var} ${h})
  if(NOT ${var})
    list(APPEND missing ${h})
  endif()
endforeach()
set(ros_libs "")
foreach(l IN LISTS AMFLOW_ROS1_LIBS)
  find_library(AMFLOW_ROS1_LIB_${l} ${l})
  if(NOT AMFLOW_ROS1_LIB_${l})
    list(APPEND missing lib${l})
  endif()
  list(APPEND ros_libs ${AMFLOW_ROS1_LIB_${l}})
endforeach()
find_package(JPEG QUIET)
find_package(PNG QUIET)
find_package(BZip2 QUIET)  # librosbag-storage-dev brings it and roslz4
if(NOT JPEG_FOUND)
  list(APPEND missing libjpeg)
endif()
if(NOT BZIP2_FOUND)
  list(APPEND missing libbz2)
endif()
if(NOT PNG_FOUND)
  list(APPEND missing libpng)
endif()
if(missing)
  message(STATUS "ros_bridge: ROS 1 not found (missing: ${missing}; "
    "scripts/install_deps.sh all installs it): converter library and tests skipped")
  return()
endif()
message(STATUS "ros_bridge: ROS 1 from ${AMFLOW_ROS1_H_ros_time_h}")

# ROS as one interface target, its headers SYSTEM so that their warnings do
# not count. rosbag/bag.h needs bookworm's ROS 2 helper include folders,
# which the .pc files do not list.
add_library(amflow_ros1 INTERFACE)
target_include_directories(amflow_ros1 SYSTEM INTERFACE ${AMFLOW_ROS1_H_ros_time_h}
  /usr/include/pluginlib /usr/include/class_loader /usr/include/rcpputils /usr/include/rcutils
  /usr/include/ament_index_cpp)
target_link_libraries(amflow_ros1 INTERFACE ${ros_libs})

add_library(amflow_ros_convert STATIC
  src/options.cpp
  src/convert_sensors.cpp
  src/compressed_image.cpp
  src/convert_state.cpp
  src/bag.cpp
  src/bag_scan.cpp
  src/live.cpp)
add_library(amflow::ros_convert ALIAS amflow_ros_convert)
target_include_directories(amflow_ros_convert PUBLIC include)
target_link_libraries(amflow_ros_convert PRIVATE amflow_ros1 Eigen3::Eigen JPEG::JPEG PNG::PNG
  BZip2::BZip2 INTERFACE amflow_ros1)
set_target_properties(amflow_ros_convert PROPERTIES
  CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON POSITION_INDEPENDENT_CODE ON)

# The plugin: node types over the library (C++20, no ROS header; the ROS
# libraries come in through amflow_ros_convert): live topics (ros_source,
# ros_sink) and bag replay (bag_player), each in its own files; plugin.cpp
# only lists them. roscpp starts threads (its poll and XML-RPC servers, the
# spinner) that live until the process exits, so the plugin is never
# unloaded (-z nodelete): a dlclose would unmap code those threads run.
amflow_add_plugin(ros_bridge SOURCES src/plugin.cpp src/ros_nodes.cpp src/bag_player.cpp
  src/bag_sink.cpp src/bag_recorder.cpp
  LINK amflow_ros_convert nlohmann_json::nlohmann_json)
target_link_options(amflow_ros_bridge PRIVATE -Wl,-z,nodelete)

# The `bag` sink's writer (`amflow run --bag`): a process of its own
# (src/bag_writer_main.cpp says why), in lib/amflow beside the video writer,
# where the sink finds it relative to the amflow executable.
add_executable(amflow_bag_writer src/bag_writer_main.cpp)
target_link_libraries(amflow_bag_writer PRIVATE amflow_ros_convert nlohmann_json::nlohmann_json)
set_target_properties(amflow_bag_writer PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON
  OUTPUT_NAME amflow-bag-writer RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib/amflow)
install(TARGETS amflow_bag_writer RUNTIME DESTINATION ${CMAKE_INSTALL_LIBDIR}/amflow)
add_dependencies(amflow_ros_bridge amflow_bag_writer)

if(AMFLOW_BUILD_TESTS)
  add_subdirectory(tests)
endif()

if(AMFLOW_BUILD_BENCHMARKS)
  # The converters' cost per message, both directions (C++17: ROS headers).
  add_executable(bench_ros_convert benchmarks/bench_ros_convert.cpp)
  target_link_libraries(bench_ros_convert PRIVATE amflow_ros_convert amflow_ros1 benchmark::benchmark)
  set_target_properties(bench_ros_convert PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON)
  # Through a live topic and back (an echo process; a roscore of its own
  # when none answers).
  add_executable(bench_ros_live benchmarks/bench_ros_live.cpp)
  target_link_libraries(bench_ros_live PRIVATE amflow_ros_convert amflow_ros1 benchmark::benchmark)
  target_compile_definitions(bench_ros_live PRIVATE AMFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  set_target_properties(bench_ros_live PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON)
endif()
