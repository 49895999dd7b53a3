# sim_mujoco: the MuJoCo simulator core (amflow_sim_core, no engine code) and
# the thin node plugin on top of it.
find_package(mujoco REQUIRED)
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  pkg_check_modules(OSMESA QUIET IMPORTED_TARGET osmesa)
endif()
if(NOT OSMESA_FOUND)
  find_library(OSMESA_LIBRARY OSMesa REQUIRED)
endif()

add_library(amflow_sim_core STATIC
  src/allocation.cpp
  src/scene.cpp
  src/arm_mjcf.cpp
  src/wind.cpp
  src/imu_model.cpp
  src/mocap.cpp
  src/lidar.cpp
  src/camera.cpp
  src/metrics.cpp
  src/simulator.cpp)
add_library(amflow::sim_core ALIAS amflow_sim_core)
target_include_directories(amflow_sim_core PUBLIC include)
target_link_libraries(amflow_sim_core PUBLIC amflow::sdk amflow::common_arm mujoco::mujoco)
if(OSMESA_FOUND)
  target_link_libraries(amflow_sim_core PRIVATE PkgConfig::OSMESA)
else()
  target_link_libraries(amflow_sim_core PRIVATE ${OSMESA_LIBRARY})
endif()
# The models folder of the source tree is the default; an installed build
# finds them under the data folder (SceneConfig::models_dir overrides both).
target_compile_definitions(amflow_sim_core PRIVATE
  AMFLOW_SIM_MODELS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/models")
set_target_properties(amflow_sim_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
install(DIRECTORY models/ DESTINATION ${AMFLOW_DATA_INSTALL_DIR}/sim_mujoco/models)

if(AMFLOW_BUILD_TESTS)
  add_executable(test_sim_mujoco
    tests/test_allocation.cpp
    tests/test_scene.cpp
    tests/test_hover.cpp
    tests/test_sensor_noise.cpp
    tests/test_lidar.cpp
    tests/test_camera.cpp
    tests/test_determinism.cpp
    tests/test_task.cpp)
  target_link_libraries(test_sim_mujoco PRIVATE amflow_sim_core GTest::gtest_main)
  # ctest -R sim selects these.
  gtest_discover_tests(test_sim_mujoco TEST_PREFIX "sim_mujoco." DISCOVERY_TIMEOUT 30)
endif()

if(AMFLOW_BUILD_BENCHMARKS)
  add_executable(bench_sim benchmarks/bench_sim.cpp)
  target_link_libraries(bench_sim PRIVATE amflow_sim_core benchmark::benchmark)
endif()
