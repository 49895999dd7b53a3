# controller_ik: the decoupled IK baseline (base PD + arm DLS IK) and a base
# pose hold. The control laws are a static library with their own unit tests;
# the node plugin is a thin layer over it.
add_library(amflow_ik_core STATIC src/dls_ik.cpp src/joint_reference.cpp)
target_include_directories(amflow_ik_core PUBLIC src)
target_link_libraries(amflow_ik_core PUBLIC amflow::sdk amflow::common_arm amflow::common_control)
set_target_properties(amflow_ik_core PROPERTIES POSITION_INDEPENDENT_CODE ON)

amflow_add_plugin(controller_ik SOURCES src/ik_nodes.cpp LINK amflow_ik_core)
target_link_options(amflow_controller_ik PRIVATE "LINKER:--exclude-libs,ALL")

if(AMFLOW_BUILD_TESTS)
  add_executable(test_controller_ik tests/test_dls_ik.cpp
    tests/test_joint_reference.cpp)
  target_link_libraries(test_controller_ik PRIVATE amflow_ik_core GTest::gtest_main)
  gtest_discover_tests(test_controller_ik TEST_PREFIX "controller_ik.")
  # Own binary: amflow_alloc_counter replaces its global operator new.
  add_executable(test_controller_ik_alloc tests/test_no_allocation.cpp)
  target_link_libraries(test_controller_ik_alloc PRIVATE amflow_ik_core amflow_alloc_counter GTest::gtest_main)
  gtest_discover_tests(test_controller_ik_alloc TEST_PREFIX "controller_ik.")

  # Closed loop through the real engine and loader: needs the simulator and
  # task plugins built next to this one.
  add_executable(test_controller_ik_pipelines tests/test_ik_pipelines.cpp)
  target_include_directories(test_controller_ik_pipelines PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_link_libraries(test_controller_ik_pipelines PRIVATE amflow_framework GTest::gtest_main)
  target_compile_definitions(test_controller_ik_pipelines PRIVATE
    AMFLOW_TEST_PLUGIN_DIR="${AMFLOW_PLUGIN_OUTPUT_DIR}"
    AMFLOW_BUILD_PLUGIN_DIR="${AMFLOW_PLUGIN_OUTPUT_DIR}"
    AMFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(test_controller_ik_pipelines amflow_controller_ik amflow_sim_mujoco
    amflow_task_peg)
  gtest_discover_tests(test_controller_ik_pipelines TEST_PREFIX "controller_ik." DISCOVERY_TIMEOUT 30)

  # The guards in closed loop through the test gates (plugins/common_control);
  # the plan-stall case runs both controllers.
  add_executable(test_ik_safety tests/test_ik_safety.cpp)
  target_include_directories(test_ik_safety PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_link_libraries(test_ik_safety PRIVATE amflow_framework GTest::gtest_main)
  target_compile_definitions(test_ik_safety PRIVATE
    AMFLOW_TEST_PLUGIN_DIR="${AMFLOW_TEST_GATES_DIR}"
    AMFLOW_BUILD_PLUGIN_DIR="${AMFLOW_PLUGIN_OUTPUT_DIR}")
  add_dependencies(test_ik_safety amflow_controller_ik amflow_controller_wbmpc amflow_sim_mujoco
    amflow_task_peg amflow_test_gates)
  gtest_discover_tests(test_ik_safety TEST_PREFIX "controller_ik." DISCOVERY_TIMEOUT 30)
endif()
