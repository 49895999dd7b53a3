# Converter checks on the ROS messages themselves: C++17, as they include ROS.
add_executable(test_ros_convert test_convert.cpp)
target_link_libraries(test_ros_convert PRIVATE amflow_ros_convert amflow_ros1 Eigen3::Eigen GTest::gmock
  GTest::gtest_main)
set_target_properties(test_ros_convert PROPERTIES CXX_STANDARD 17)
gtest_discover_tests(test_ros_convert TEST_PREFIX "ros_bridge." DISCOVERY_TIMEOUT 30)

# Bag round trips of amflow's own messages (C++20: the SDK) and the
# independent reader and writer (python3-rosbag under /usr/bin/python3).
add_executable(test_ros_bag test_bag_roundtrip.cpp test_bag_errors.cpp test_bag_python.cpp)
target_link_libraries(test_ros_bag PRIVATE amflow_ros_convert amflow::sdk GTest::gmock GTest::gtest_main)
target_compile_definitions(test_ros_bag PRIVATE
  AMFLOW_ROS_TEST_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
gtest_discover_tests(test_ros_bag TEST_PREFIX "ros_bridge." DISCOVERY_TIMEOUT 30)

# The record stream of `amflow run --bag` (wire.hpp; C++20 here, C++17 in
# the writer).
add_executable(test_ros_wire test_wire.cpp)
target_link_libraries(test_ros_wire PRIVATE amflow::sdk GTest::gmock GTest::gtest_main)
target_include_directories(test_ros_wire PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../include)
gtest_discover_tests(test_ros_wire TEST_PREFIX "ros_bridge." DISCOVERY_TIMEOUT 30)

