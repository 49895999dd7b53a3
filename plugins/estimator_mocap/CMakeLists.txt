# Motion capture + IMU → base state (the indoor estimator).
add_library(amflow_mocap_filter STATIC src/mocap_imu_filter.cpp)
target_include_directories(amflow_mocap_filter PUBLIC src)
target_link_libraries(amflow_mocap_filter PUBLIC amflow::sdk)
set_target_properties(amflow_mocap_filter PROPERTIES POSITION_INDEPENDENT_CODE ON)

amflow_add_plugin(estimator_mocap SOURCES src/estimator_mocap_node.cpp LINK amflow_mocap_filter)

if(AMFLOW_BUILD_TESTS)
  add_executable(test_estimator_mocap tests/test_mocap_filter.cpp)
  target_include_directories(test_estimator_mocap PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_link_libraries(test_estimator_mocap PRIVATE amflow_mocap_filter amflow_framework GTest::gtest_main)
  target_compile_definitions(test_estimator_mocap PRIVATE
    AMFLOW_TEST_PLUGIN_DIR="${CMAKE_BINARY_DIR}/tests/plugins"
    AMFLOW_BUILD_PLUGIN_DIR="${AMFLOW_PLUGIN_OUTPUT_DIR}")
  add_dependencies(test_estimator_mocap amflow_estimator_mocap amflow_sim_mujoco)
  gtest_discover_tests(test_estimator_mocap TEST_PREFIX "estimator_mocap." DISCOVERY_TIMEOUT 30)
endif()
