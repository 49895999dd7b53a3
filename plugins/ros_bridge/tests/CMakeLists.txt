# Converter checks on the ROS messages themselves: C++17, as they include ROS.
add_executable(test_ros_convert test_convert.cpp)
target_link_libraries(test_ros_convert PRIVATE amflow_ros_convert amflow_ros1 Eigen3::Eigen GTest::gmock
  GTest::gtest_main)
set_target_properties(test_ros_convert PROPERTIES CXX_STANDARD 17)
gtest_discover_tests(test_ros_convert TEST_PREFIX "ros_bridge." DISCOVERY_TIMEOUT 30)

# Bag round trips of amflow's own messages (C++20: the SDK) and the
# independent reader and writer (python3-rosbag under /usr/bin/python3).
# Bags cut off mid-recording against python3-rosbag and `rosbag reindex`
# (bag_layout.py).
add_executable(test_ros_bag test_bag_roundtrip.cpp test_bag_errors.cpp test_bag_python.cpp
  test_bag_truncated.cpp)
target_link_libraries(test_ros_bag PRIVATE amflow_ros_convert amflow::sdk GTest::gmock GTest::gtest_main
  nlohmann_json::nlohmann_json)
target_compile_definitions(test_ros_bag PRIVATE
  AMFLOW_ROS_TEST_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
gtest_discover_tests(test_ros_bag TEST_PREFIX "ros_bridge." DISCOVERY_TIMEOUT 30)

# The record stream of `amflow run --bag` (wire.hpp; C++20 here, C++17 in
# the writer).
add_executable(test_ros_wire test_wire.cpp)
target_link_libraries(test_ros_wire PRIVATE amflow::sdk GTest::gmock GTest::gtest_main)
target_include_directories(test_ros_wire PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../include)
gtest_discover_tests(test_ros_wire TEST_PREFIX "ros_bridge." DISCOVERY_TIMEOUT 30)

# `amflow run --bag` end to end: the main job's bag read with python3-rosbag
# and cross-checked with run.db; a killed run; bad input.
add_executable(test_run_bag test_run_bag.cpp)
target_link_libraries(test_run_bag PRIVATE GTest::gmock GTest::gtest_main
  nlohmann_json::nlohmann_json)
target_include_directories(test_run_bag PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../include)
target_compile_definitions(test_run_bag PRIVATE
  AMFLOW_ROS_TEST_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
  AMFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  AMFLOW_EXE="$<TARGET_FILE:amflow>"
  AMFLOW_BAG_WRITER_EXE="$<TARGET_FILE:amflow_bag_writer>")
add_dependencies(test_run_bag main_job amflow_bag_writer)
gtest_discover_tests(test_run_bag TEST_PREFIX "ros_bridge." DISCOVERY_TIMEOUT 30
  PROPERTIES TIMEOUT 600)

# Live topics against ROS's own tools (rosbag record/play, rostopic) on a
# real master: a private roscore per build folder, started and stopped by
# ctest's fixture `roscore` (scripts/roscore.sh), on a port of its own so
# that two builds' tests do not meet. The tests use the same topics (the
# main job's, /imu ...), so they take turns (RESOURCE_LOCK) under ctest -j.
string(MD5 amflow_build_hash "${CMAKE_BINARY_DIR}")
string(SUBSTRING "${amflow_build_hash}" 0 3 amflow_port_hex)
math(EXPR AMFLOW_ROSCORE_PORT "20000 + 0x${amflow_port_hex}")
set(AMFLOW_ROSCORE_DIR ${CMAKE_BINARY_DIR}/roscore)
set(AMFLOW_ROS_TEST_ENV "ROS_MASTER_URI=http://127.0.0.1:${AMFLOW_ROSCORE_PORT}"
  "ROS_HOME=${AMFLOW_ROSCORE_DIR}" "ROS_LOG_DIR=${AMFLOW_ROSCORE_DIR}/log")
add_test(NAME ros_bridge.roscore.start
  COMMAND ${PROJECT_SOURCE_DIR}/scripts/roscore.sh start ${AMFLOW_ROSCORE_DIR} ${AMFLOW_ROSCORE_PORT})
set_tests_properties(ros_bridge.roscore.start PROPERTIES FIXTURES_SETUP roscore TIMEOUT 90)
add_test(NAME ros_bridge.roscore.stop
  COMMAND ${PROJECT_SOURCE_DIR}/scripts/roscore.sh stop ${AMFLOW_ROSCORE_DIR})
set_tests_properties(ros_bridge.roscore.stop PROPERTIES FIXTURES_CLEANUP roscore TIMEOUT 60)

add_executable(test_ros_live test_live.cpp)
target_link_libraries(test_ros_live PRIVATE amflow_ros_convert GTest::gmock GTest::gtest_main)
set_target_properties(test_ros_live PROPERTIES CXX_STANDARD 17)
target_compile_definitions(test_ros_live PRIVATE AMFLOW_ROS_TEST_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
gtest_discover_tests(test_ros_live TEST_PREFIX "ros_bridge." DISCOVERY_TIMEOUT 30
  PROPERTIES FIXTURES_REQUIRED roscore RESOURCE_LOCK roscore_topics
  ENVIRONMENT "${AMFLOW_ROS_TEST_ENV}" TIMEOUT 300)

# ros_source and ros_sink in pipelines: the main job and its robot as two
# amflow processes on the fixture's roscore, bad stamps, configure errors.
add_executable(test_ros_live_nodes test_live_nodes.cpp)
target_link_libraries(test_ros_live_nodes PRIVATE GTest::gmock GTest::gtest_main
  nlohmann_json::nlohmann_json)
target_compile_definitions(test_ros_live_nodes PRIVATE
  AMFLOW_ROS_TEST_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
  AMFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  AMFLOW_EXE="$<TARGET_FILE:amflow>")
add_dependencies(test_ros_live_nodes main_job amflow_ros_bridge)
gtest_discover_tests(test_ros_live_nodes TEST_PREFIX "ros_bridge." DISCOVERY_TIMEOUT 30
  PROPERTIES FIXTURES_REQUIRED roscore RESOURCE_LOCK roscore_topics
  ENVIRONMENT "${AMFLOW_ROS_TEST_ENV}" TIMEOUT 300)

# bag_player end to end: a main-job bag replayed through the LIO reproduces
# its estimate (pipelines/ros/lio_replay.yaml); a python3-rosbag bag; bad input.
add_executable(test_bag_player test_bag_player.cpp)
target_link_libraries(test_bag_player PRIVATE amflow_ros_convert GTest::gmock GTest::gtest_main
  nlohmann_json::nlohmann_json)
target_compile_definitions(test_bag_player PRIVATE
  AMFLOW_ROS_TEST_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
  AMFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  AMFLOW_EXE="$<TARGET_FILE:amflow>")
add_dependencies(test_bag_player main_job amflow_bag_writer amflow_ros_bridge)
gtest_discover_tests(test_bag_player TEST_PREFIX "ros_bridge." DISCOVERY_TIMEOUT 30
  PROPERTIES TIMEOUT 600)
