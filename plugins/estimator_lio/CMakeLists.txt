# LiDAR-inertial odometry (the outdoor estimator): the algorithm core as a
# plain static library (Eigen only, no engine code), the thin node on top.
add_library(amflow_lio STATIC
  src/state.cpp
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
    tests/test_filter.cpp
    tests/test_real_scans.cpp)
  target_link_libraries(test_estimator_lio PRIVATE amflow_lio GTest::gtest_main)
  target_compile_definitions(test_estimator_lio PRIVATE
    AMFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(test_estimator_lio TEST_PREFIX "estimator_lio." DISCOVERY_TIMEOUT 30)
endif()
