# Odometry evaluation: a waypoint base reference and accuracy metrics against
# ground truth (plain classes in a static library, thin nodes on top).
add_library(amflow_odometry_eval STATIC src/waypoint_trajectory.cpp src/odometry_metrics.cpp)
target_include_directories(amflow_odometry_eval PUBLIC src)
target_link_libraries(amflow_odometry_eval PUBLIC amflow::sdk)
set_target_properties(amflow_odometry_eval PROPERTIES POSITION_INDEPENDENT_CODE ON)

amflow_add_plugin(eval_odometry SOURCES src/eval_nodes.cpp LINK amflow_odometry_eval)

if(AMFLOW_BUILD_TESTS)
  add_executable(test_eval_odometry tests/test_eval_odometry.cpp)
  target_link_libraries(test_eval_odometry PRIVATE amflow_odometry_eval GTest::gtest_main)
  gtest_discover_tests(test_eval_odometry TEST_PREFIX "eval_odometry." DISCOVERY_TIMEOUT 30)
endif()
