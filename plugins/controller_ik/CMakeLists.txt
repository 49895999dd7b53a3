# controller_ik: the decoupled IK baseline (base PD + arm DLS IK) and a base
# pose hold. The control laws are a static library with their own unit tests.
add_library(amflow_ik_core STATIC src/dls_ik.cpp src/base_pd.cpp)
target_include_directories(amflow_ik_core PUBLIC src)
target_link_libraries(amflow_ik_core PUBLIC amflow::sdk amflow::common_arm)
set_target_properties(amflow_ik_core PROPERTIES POSITION_INDEPENDENT_CODE ON)

if(AMFLOW_BUILD_TESTS)
  add_executable(test_controller_ik tests/test_dls_ik.cpp tests/test_base_pd.cpp)
  target_link_libraries(test_controller_ik PRIVATE amflow_ik_core GTest::gtest_main)
  gtest_discover_tests(test_controller_ik TEST_PREFIX "controller_ik.")
endif()
