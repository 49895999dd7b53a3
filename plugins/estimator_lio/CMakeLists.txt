# LiDAR-inertial odometry (the outdoor estimator): the algorithm core as a
# plain static library (Eigen only, no engine code), the thin node on top.

add_library(amflow_lio STATIC
  src/state.cpp
  src/imu_gate.cpp
  src/imu_propagation.cpp
  src/static_init.cpp
  src/voxel_filter.cpp
  src/voxel_map.cpp
  src/plane_fit.cpp
  src/undistort.cpp
  src/scan_matcher.cpp
  src/lio_filter.cpp
  src/registration.cpp)
add_library(amflow::lio ALIAS amflow_lio)
target_include_directories(amflow_lio PUBLIC include)
target_link_libraries(amflow_lio PUBLIC amflow::sdk)
set_target_properties(amflow_lio PROPERTIES POSITION_INDEPENDENT_CODE ON
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)

amflow_add_plugin(estimator_lio SOURCES src/lio_node.cpp LINK amflow_lio)
target_link_options(amflow_estimator_lio PRIVATE "LINKER:--exclude-libs,ALL")

if(AMFLOW_BUILD_TESTS)
  add_executable(test_estimator_lio
    tests/test_state.cpp
    tests/test_propagation.cpp
    tests/test_map.cpp
    tests/test_undistort.cpp
    tests/test_iekf.cpp
    tests/test_filter.cpp)
  target_link_libraries(test_estimator_lio PRIVATE amflow_lio GTest::gtest_main)
  gtest_discover_tests(test_estimator_lio TEST_PREFIX "estimator_lio." DISCOVERY_TIMEOUT 30)

  # Real scans (PLY files) read through PCL (plugins/pcl_io): skipped without it.
  if(TARGET amflow_cloud_io)
    add_executable(test_lio_real_scans tests/test_real_scans.cpp)
    target_link_libraries(test_lio_real_scans PRIVATE amflow_lio amflow_cloud_io GTest::gtest_main)
    target_compile_definitions(test_lio_real_scans PRIVATE
      AMFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    gtest_discover_tests(test_lio_real_scans TEST_PREFIX "estimator_lio." DISCOVERY_TIMEOUT 30)
  endif()

  # The node through the real loader and engine, against the simulator.
  add_executable(test_lio_pipelines tests/test_lio_pipelines.cpp)
  target_include_directories(test_lio_pipelines PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_link_libraries(test_lio_pipelines PRIVATE amflow_framework GTest::gtest_main)
  target_compile_definitions(test_lio_pipelines PRIVATE
    AMFLOW_TEST_PLUGIN_DIR="${CMAKE_BINARY_DIR}/tests/plugins"
    AMFLOW_BUILD_PLUGIN_DIR="${AMFLOW_PLUGIN_OUTPUT_DIR}")
  add_dependencies(test_lio_pipelines amflow_estimator_lio amflow_sim_mujoco amflow_controller_ik
    amflow_eval_odometry)
  gtest_discover_tests(test_lio_pipelines TEST_PREFIX "estimator_lio." DISCOVERY_TIMEOUT 30
    PROPERTIES TIMEOUT 120)

  # The map saved as PCD (pipelines/lio_outdoor_map.yaml): needs pcl_io (PCL).
  if(TARGET amflow_pcl_io)
    add_executable(test_lio_map tests/test_lio_map.cpp)
    target_include_directories(test_lio_map PRIVATE ${PROJECT_SOURCE_DIR}/tests)
    target_link_libraries(test_lio_map PRIVATE amflow_framework amflow_cloud_io GTest::gtest_main)
    target_compile_definitions(test_lio_map PRIVATE
      AMFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
      AMFLOW_TEST_PLUGIN_DIR="${CMAKE_BINARY_DIR}/tests/plugins"
      AMFLOW_BUILD_PLUGIN_DIR="${AMFLOW_PLUGIN_OUTPUT_DIR}")
    add_dependencies(test_lio_map amflow_pcl_io amflow_estimator_lio amflow_sim_mujoco
      amflow_controller_ik amflow_eval_odometry)
    gtest_discover_tests(test_lio_map TEST_PREFIX "estimator_lio." DISCOVERY_TIMEOUT 30
      PROPERTIES TIMEOUT 120)
  endif()
endif()

if(AMFLOW_BUILD_BENCHMARKS AND TARGET amflow_sim_core)
  # Real simulator scans as input: links the simulator core (benchmark only).
  add_executable(bench_lio benchmarks/bench_lio.cpp)
  target_link_libraries(bench_lio PRIVATE amflow_lio amflow_sim_core benchmark::benchmark)
endif()
if(AMFLOW_BUILD_TESTS AND TARGET amflow_test_gates)
  # The watchdogs (lidar_timeout, imu_timeout) with the test gates of
  # plugins/common_control stopping the sensors.
  add_executable(test_lio_watchdog tests/test_lio_watchdog.cpp)
  target_include_directories(test_lio_watchdog PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_link_libraries(test_lio_watchdog PRIVATE amflow_framework GTest::gtest_main)
  target_compile_definitions(test_lio_watchdog PRIVATE
    AMFLOW_TEST_PLUGIN_DIR="${AMFLOW_TEST_GATES_DIR}"
    AMFLOW_BUILD_PLUGIN_DIR="${AMFLOW_PLUGIN_OUTPUT_DIR}")
  add_dependencies(test_lio_watchdog amflow_estimator_lio amflow_sim_mujoco amflow_controller_ik
    amflow_test_gates)
  gtest_discover_tests(test_lio_watchdog TEST_PREFIX "estimator_lio." DISCOVERY_TIMEOUT 30)
endif()

