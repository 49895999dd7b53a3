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
  src/simulator.cpp
  src/handheld.cpp
  src/mujoco_errors.cpp)
add_library(amflow::sim_core ALIAS amflow_sim_core)
target_include_directories(amflow_sim_core PUBLIC include)
target_link_libraries(amflow_sim_core PUBLIC amflow::sdk amflow::common_arm amflow::common_task mujoco::mujoco)
if(OSMESA_FOUND)
  target_link_libraries(amflow_sim_core PRIVATE PkgConfig::OSMESA)
else()
  target_link_libraries(amflow_sim_core PRIVATE ${OSMESA_LIBRARY})
endif()
# Models: SceneConfig::models_dir, else $AMFLOW_SIM_MODELS_DIR, the source
# tree, the installed data folder, then $AMFLOW_DATA_PATH/sim_mujoco/models.
target_compile_definitions(amflow_sim_core PRIVATE
  AMFLOW_SIM_MODELS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/models"
  AMFLOW_SIM_INSTALLED_MODELS_DIR="${CMAKE_INSTALL_PREFIX}/${AMFLOW_DATA_INSTALL_DIR}/sim_mujoco/models")
# Hidden: linked into the plugin module, nothing of the core may leak out of
# it (two plugins with different copies must not interpose each other).
set_target_properties(amflow_sim_core PROPERTIES POSITION_INDEPENDENT_CODE ON
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
install(DIRECTORY models/ DESTINATION ${AMFLOW_DATA_INSTALL_DIR}/sim_mujoco/models)

# The node plugin (MODULE, hidden visibility) over the core.
amflow_add_plugin(sim_mujoco SOURCES src/nodes/mujoco_sim_node.cpp LINK amflow_sim_core)
# Static libraries' symbols (common_arm's too) stay inside the module.
target_link_options(amflow_sim_mujoco PRIVATE "LINKER:--exclude-libs,ALL")

if(AMFLOW_BUILD_TESTS)
  add_executable(test_sim_mujoco
    tests/test_allocation.cpp
    tests/test_scene.cpp
    tests/test_hover.cpp
    tests/test_sensor_noise.cpp
    tests/test_lidar.cpp
    tests/test_camera.cpp
    tests/test_determinism.cpp
    tests/test_task.cpp
    tests/test_handheld.cpp)
  target_sources(test_sim_mujoco PRIVATE tests/test_plugin_manifest.cpp)
  target_link_libraries(test_sim_mujoco PRIVATE amflow_sim_core GTest::gtest_main ${CMAKE_DL_LIBS})
  add_dependencies(test_sim_mujoco amflow_sim_mujoco)
  target_compile_definitions(test_sim_mujoco PRIVATE
    AMFLOW_SIM_PLUGIN_PATH="$<TARGET_FILE:amflow_sim_mujoco>")
  # ctest -R sim selects these.
  gtest_discover_tests(test_sim_mujoco TEST_PREFIX "sim_mujoco." DISCOVERY_TIMEOUT 30)
endif()

if(AMFLOW_BUILD_TESTS)
  # The node through the real engine and loader.
  add_executable(test_sim_node tests/test_node.cpp)
  target_include_directories(test_sim_node PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_link_libraries(test_sim_node PRIVATE amflow_framework GTest::gtest_main)
  target_compile_definitions(test_sim_node PRIVATE
    AMFLOW_TEST_PLUGIN_DIR="${CMAKE_BINARY_DIR}/tests/plugins"
    AMFLOW_BUILD_PLUGIN_DIR="${AMFLOW_PLUGIN_OUTPUT_DIR}")
  add_dependencies(test_sim_node amflow_sim_mujoco)
  gtest_discover_tests(test_sim_node TEST_PREFIX "sim_mujoco." DISCOVERY_TIMEOUT 30)
endif()

if(AMFLOW_BUILD_BENCHMARKS)
  add_executable(bench_sim benchmarks/bench_sim.cpp)
  target_link_libraries(bench_sim PRIVATE amflow_sim_core benchmark::benchmark)
endif()

if(AMFLOW_BUILD_TESTS)
  # The node's command check (header in src/nodes), as a unit.
  add_executable(test_sim_command_check tests/test_command_check.cpp)
  target_include_directories(test_sim_command_check PRIVATE src/nodes)
  target_link_libraries(test_sim_command_check PRIVATE amflow::sdk GTest::gtest_main)
  gtest_discover_tests(test_sim_command_check TEST_PREFIX "sim_mujoco.")
endif()
