# Whole-body MPC (paper section "Whole-Body Model Predictive Control"): the
# algorithm core as a plain static library, free of engine code, so that the
# plugin node, tests and benchmarks share it.
add_library(amflow_wbmpc_core STATIC
  src/model.cpp
  src/options.cpp
  src/fallback.cpp
  src/riccati_ipm.cpp
  src/whole_body_mpc.cpp)
add_library(amflow::wbmpc_core ALIAS amflow_wbmpc_core)
target_include_directories(amflow_wbmpc_core PUBLIC include)
target_link_libraries(amflow_wbmpc_core PUBLIC amflow::sdk amflow::common_arm amflow::common_control)
set_target_properties(amflow_wbmpc_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
# The solver is small fixed-size linear algebra in tight loops: -O3 (portable,
# no -march) lets GCC unroll and vectorise them. Only in optimised builds.
target_compile_options(amflow_wbmpc_core PRIVATE $<$<CONFIG:Release,RelWithDebInfo>:-O3>)

if(AMFLOW_BUILD_TESTS)
  find_package(Ceres REQUIRED)
  add_executable(test_wbmpc
    tests/test_arm_jacobian.cpp
    tests/test_dynamics.cpp
    tests/test_fallback.cpp
    tests/test_force_observer.cpp
    tests/test_options.cpp
    tests/test_riccati_ipm.cpp
    tests/test_rti_vs_ceres.cpp)
  target_link_libraries(test_wbmpc PRIVATE amflow_wbmpc_core Ceres::ceres GTest::gtest_main)
  gtest_discover_tests(test_wbmpc TEST_PREFIX "wbmpc." DISCOVERY_TIMEOUT 60)
  # Own binary: amflow_alloc_counter replaces its global operator new.
  add_executable(test_wbmpc_alloc tests/test_no_allocation.cpp)
  target_link_libraries(test_wbmpc_alloc PRIVATE amflow_wbmpc_core amflow_alloc_counter GTest::gtest_main)
  gtest_discover_tests(test_wbmpc_alloc TEST_PREFIX "wbmpc.")
endif()

if(AMFLOW_BUILD_BENCHMARKS)
  add_executable(bench_wbmpc_rti benchmarks/bench_rti.cpp)
  target_link_libraries(bench_wbmpc_rti PRIVATE amflow_wbmpc_core amflow_alloc_counter benchmark::benchmark)
endif()

# The node plugin over the core.
amflow_add_plugin(controller_wbmpc SOURCES src/nodes/wbmpc_node.cpp LINK amflow_wbmpc_core)
target_link_options(amflow_controller_wbmpc PRIVATE "LINKER:--exclude-libs,ALL")

if(AMFLOW_BUILD_TESTS)
  # Through the real engine and loader, with the simulator in the loop.
  add_executable(test_wbmpc_node tests/test_node.cpp)
  target_include_directories(test_wbmpc_node PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_link_libraries(test_wbmpc_node PRIVATE amflow_framework GTest::gtest_main)
  target_compile_definitions(test_wbmpc_node PRIVATE
    AMFLOW_TEST_PLUGIN_DIR="${CMAKE_BINARY_DIR}/tests/plugins"
    AMFLOW_BUILD_PLUGIN_DIR="${AMFLOW_PLUGIN_OUTPUT_DIR}")
  add_dependencies(test_wbmpc_node amflow_controller_wbmpc amflow_sim_mujoco amflow_task_peg)
  gtest_discover_tests(test_wbmpc_node TEST_PREFIX "wbmpc." DISCOVERY_TIMEOUT 60)
endif()

if(AMFLOW_BUILD_TESTS)
  # The fallback and the guards in closed loop, with the test gates.
  add_executable(test_wbmpc_safety tests/test_safety.cpp)
  target_include_directories(test_wbmpc_safety PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_link_libraries(test_wbmpc_safety PRIVATE amflow_framework GTest::gtest_main)
  target_compile_definitions(test_wbmpc_safety PRIVATE
    AMFLOW_TEST_PLUGIN_DIR="${AMFLOW_TEST_GATES_DIR}"
    AMFLOW_BUILD_PLUGIN_DIR="${AMFLOW_PLUGIN_OUTPUT_DIR}")
  add_dependencies(test_wbmpc_safety amflow_controller_wbmpc amflow_sim_mujoco amflow_task_peg
    amflow_test_gates)
  gtest_discover_tests(test_wbmpc_safety TEST_PREFIX "wbmpc." DISCOVERY_TIMEOUT 60)
endif()
