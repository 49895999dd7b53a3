# Shared control code of the two controllers (controller_wbmpc, controller_ik):
# the saturated base PD (the IK baseline's base law and the MPC's fallback),
# the input guards with their "hold, then descend" reaction, the command
# clamp and the cross-fade between laws. Plain static library, no engine code.
add_library(amflow_common_control STATIC
  src/base_pd.cpp
  src/command_limits.cpp
  src/safe_reaction.cpp
  src/safety_supervisor.cpp
  src/watchdog.cpp)
add_library(amflow::common_control ALIAS amflow_common_control)
target_include_directories(amflow_common_control PUBLIC include)
target_link_libraries(amflow_common_control PUBLIC amflow::sdk)
set_target_properties(amflow_common_control PROPERTIES POSITION_INDEPENDENT_CODE ON)

if(AMFLOW_BUILD_TESTS)
  add_executable(test_common_control tests/test_base_pd.cpp tests/test_guards.cpp
    tests/test_safe_reaction.cpp)
  target_link_libraries(test_common_control PRIVATE amflow_common_control amflow::common_arm
    GTest::gtest_main)
  gtest_discover_tests(test_common_control TEST_PREFIX "common_control.")
endif()

if(AMFLOW_BUILD_TESTS)
  # Test gates for the controllers' closed-loop guard tests: a plugin of its
  # own in a folder of its own (not installed, not on the default search path).
  set(AMFLOW_TEST_GATES_DIR "${CMAKE_CURRENT_BINARY_DIR}/test_plugins" CACHE INTERNAL "")
  add_library(amflow_test_gates MODULE tests/gate_plugin.cpp)
  target_link_libraries(amflow_test_gates PRIVATE amflow::sdk)
  set_target_properties(amflow_test_gates PROPERTIES PREFIX "" OUTPUT_NAME amflow_test_gates
    CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON
    LIBRARY_OUTPUT_DIRECTORY "${AMFLOW_TEST_GATES_DIR}")
endif()
