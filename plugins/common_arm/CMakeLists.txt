# Shared arm kinematics: one description used by the simulator, the MPC and IK.
add_library(amflow_common_arm STATIC src/arm_description.cpp src/arm_jacobian.cpp)
add_library(amflow::common_arm ALIAS amflow_common_arm)
target_include_directories(amflow_common_arm PUBLIC include)
target_link_libraries(amflow_common_arm PUBLIC amflow::sdk)
set_target_properties(amflow_common_arm PROPERTIES POSITION_INDEPENDENT_CODE ON)

if(AMFLOW_BUILD_TESTS)
  add_executable(test_common_arm tests/test_arm_description.cpp)
  target_link_libraries(test_common_arm PRIVATE amflow_common_arm GTest::gtest_main)
  gtest_discover_tests(test_common_arm)
endif()
