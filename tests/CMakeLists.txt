# Engine tests, test plugins (healthy and deliberately broken) and the
# pipeline fixtures.
set(AMFLOW_TEST_PLUGIN_DIR "${CMAKE_BINARY_DIR}/tests/plugins")
foreach(p testkit broken_no_manifest broken_wrong_abi broken_wrong_compiler broken_ctor_throws
          broken_step_throws broken_duplicate_type broken_missing_symbol broken_plan_layout
          clashing_type broken_command_table)
  add_library(amflow_${p} MODULE plugins/${p}.cpp)
  target_link_libraries(amflow_${p} PRIVATE amflow::sdk)
  set_target_properties(amflow_${p} PROPERTIES PREFIX "" CXX_VISIBILITY_PRESET hidden
    VISIBILITY_INLINES_HIDDEN ON LIBRARY_OUTPUT_DIRECTORY "${AMFLOW_TEST_PLUGIN_DIR}")
  list(APPEND AMFLOW_TEST_PLUGINS amflow_${p})
endforeach()

set(test_defs
  AMFLOW_TEST_PLUGIN_DIR="${AMFLOW_TEST_PLUGIN_DIR}"
  AMFLOW_BUILD_PLUGIN_DIR="${AMFLOW_PLUGIN_OUTPUT_DIR}"
  AMFLOW_TEST_PIPELINE_DIR="${CMAKE_CURRENT_SOURCE_DIR}/pipelines"
  AMFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  AMFLOW_PROJECT_VERSION="${amflow_VERSION}"
  AMFLOW_EXE="$<TARGET_FILE:amflow>"
  AMFLOW_FAKE_RUN="${CMAKE_CURRENT_SOURCE_DIR}/scripts/fake_amflow_run.sh")

add_executable(test_engine
  test_pipeline_fixtures.cpp
  test_pipeline_loader.cpp
  test_plugin_loader.cpp
  test_plugin_index.cpp
  test_engine.cpp
  test_ages.cpp
  test_faults.cpp
  test_sdk.cpp
  test_message_fields.cpp
  test_cli.cpp
  test_run_session.cpp
  test_compare.cpp
  test_provenance.cpp
  test_recording.cpp
  test_shipped_pipelines.cpp
  test_wiring.cpp)
if(TARGET amflow_policy_diffusion)
  target_sources(test_engine PRIVATE test_end_to_end.cpp)
endif()
target_link_libraries(test_engine PRIVATE amflow_framework GTest::gtest_main SQLite::SQLite3 nlohmann_json::nlohmann_json)
target_compile_definitions(test_engine PRIVATE ${test_defs})
add_dependencies(test_engine ${AMFLOW_TEST_PLUGINS} amflow amflow_basic amflow_sim_mujoco
  amflow_task_peg amflow_controller_wbmpc amflow_estimator_mocap)
if(TARGET amflow_policy_diffusion)
  # The shipped policy pipelines and `amflow train` (the plugin's command).
  add_dependencies(test_engine amflow_policy_diffusion amflow_policy_tools amflow_estimator_lio
    amflow_controller_ik)
  target_compile_definitions(test_engine PRIVATE AMFLOW_TEST_HAVE_POLICY)
endif()
if(TARGET amflow_pcl_io)
  # pipelines/lio_outdoor_map.yaml names pcl_io, built only with PCL: without
  # it the shipped-pipeline test leaves that pipeline out.
  add_dependencies(test_engine amflow_pcl_io)
  target_compile_definitions(test_engine PRIVATE AMFLOW_TEST_HAVE_PCL_IO)
endif()
if(TARGET amflow_camera_opencv)
  # pipelines/examples/camera_file.yaml (the node starts its capture process at configure).
  add_dependencies(test_engine amflow_camera_opencv)
endif()
gtest_discover_tests(test_engine DISCOVERY_TIMEOUT 60)

# The episode video: decoded back with OpenCV's VideoCapture.
add_executable(test_video test_video.cpp)
target_include_directories(test_video SYSTEM PRIVATE ${AMFLOW_OPENCV_INCLUDE_DIR})
target_link_libraries(test_video PRIVATE amflow_framework GTest::gtest_main ${AMFLOW_OPENCV_LIBRARIES})
target_compile_definitions(test_video PRIVATE ${test_defs})
add_dependencies(test_video ${AMFLOW_TEST_PLUGINS} amflow amflow_video_writer amflow_sim_mujoco)
gtest_discover_tests(test_video DISCOVERY_TIMEOUT 60)

# The SDK's binary-interface record (sdk/abi.txt): fails when a header under
# sdk/include/amflow/ changes without AMFLOW_SDK_ABI_VERSION changing.
add_executable(sdk_abi_check sdk_abi_check.cpp)
target_include_directories(sdk_abi_check PRIVATE ${PROJECT_SOURCE_DIR}/sdk/include)
add_test(NAME sdk_abi_record COMMAND sdk_abi_check ${PROJECT_SOURCE_DIR})
# The framework's layers (framework/<layer>/): no layer includes a higher
# one's header or links its target, and no framework file includes a plugin's.
add_test(NAME framework_layers COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_layers.py
  ${PROJECT_SOURCE_DIR})
add_test(NAME framework_layers_self_test
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_layers.py --self-test)
# Every function in framework/**/*.cpp at most 80 lines, signature to closing
# brace (a brace-matching scan; --list prints the long ones).
add_test(NAME framework_function_length
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_function_length.py ${PROJECT_SOURCE_DIR})
add_test(NAME framework_function_length_self_test
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_function_length.py --self-test)

# The build-identity script (cmake/amflow_build_info.cmake): the commit of a
# checkout, "unknown" outside one, and no rewrite when nothing changed.
find_package(Git QUIET)
add_test(NAME build_info_script
  COMMAND ${CMAKE_COMMAND}
    -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/build-info-test
    -DGIT_EXECUTABLE=${GIT_EXECUTABLE}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/build_info_script.cmake)

# The out-of-tree plugin example, built against a temporary install of amflow.
add_test(NAME example_thirdparty_plugin
  COMMAND ${CMAKE_COMMAND}
    -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DBUILD_DIR=${CMAKE_BINARY_DIR}
    -DWORK_DIR=${CMAKE_BINARY_DIR}/example-thirdparty
    -DGENERATOR=${CMAKE_GENERATOR}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/run_thirdparty_example.cmake)
set_tests_properties(example_thirdparty_plugin PROPERTIES TIMEOUT 600)

# The paper's-table script (share/paper_table.py) on synthetic run folders.
find_program(AMFLOW_PYTHON3 python3)
if(AMFLOW_PYTHON3)
  add_test(NAME paper_table_script
           COMMAND ${AMFLOW_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/scripts/test_paper_table.py)
endif()

# The paired tests against SciPy (python3-scipy): Debian's interpreter, since
# a python3 earlier on PATH may lack SciPy; skipped (77) where SciPy is absent.
add_executable(stats_reference stats_reference.cpp)
target_link_libraries(stats_reference PRIVATE amflow_framework nlohmann_json::nlohmann_json)
find_program(AMFLOW_SYSTEM_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(AMFLOW_SYSTEM_PYTHON3)
  add_test(NAME Stats.scipy_reference
           COMMAND ${AMFLOW_SYSTEM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/scripts/test_stats_scipy.py
                   $<TARGET_FILE:stats_reference>)
  set_tests_properties(Stats.scipy_reference PROPERTIES SKIP_RETURN_CODE 77)
  # share/report.py's series plots: units and frames from run.db on the axes.
  add_test(NAME Report.series_axes_have_units
           COMMAND ${AMFLOW_SYSTEM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/scripts/test_report_labels.py)
  set_tests_properties(Report.series_axes_have_units PROPERTIES SKIP_RETURN_CODE 77)
endif()

# A real one-node Slurm cluster (scripts/slurm_cluster.sh, docs/slurm.md) for
# the tests that talk to Slurm: started once before them and stopped after,
# in its own folder and on its own ports, so other build folders' clusters and
# ctest -j do not collide with it. Where the daemons cannot run (not root, no
# passwordless sudo) start and the tests exit 77: skipped.
set(AMFLOW_SLURM_DIR "${CMAKE_BINARY_DIR}/slurm-cluster")
add_test(NAME slurm_cluster_start
         COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/slurm_cluster.sh start ${AMFLOW_SLURM_DIR})
add_test(NAME slurm_cluster_stop
         COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/slurm_cluster.sh stop ${AMFLOW_SLURM_DIR})
set_tests_properties(slurm_cluster_start PROPERTIES FIXTURES_SETUP slurm TIMEOUT 90
                     SKIP_RETURN_CODE 77 LABELS slurm)
set_tests_properties(slurm_cluster_stop PROPERTIES FIXTURES_CLEANUP slurm TIMEOUT 90
                     SKIP_RETURN_CODE 77 LABELS slurm)
set(slurm_test_env "SLURM_CONF=${AMFLOW_SLURM_DIR}/slurm.conf")
# amflow compare --executor slurm on that cluster.
add_executable(test_compare_slurm test_compare_slurm.cpp)
target_link_libraries(test_compare_slurm PRIVATE amflow_framework GTest::gtest_main nlohmann_json::nlohmann_json)
target_compile_definitions(test_compare_slurm PRIVATE ${test_defs})
add_dependencies(test_compare_slurm amflow amflow_basic)
gtest_discover_tests(test_compare_slurm DISCOVERY_TIMEOUT 60
  PROPERTIES FIXTURES_REQUIRED slurm ENVIRONMENT "${slurm_test_env}" LABELS slurm TIMEOUT 300
             SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")
add_test(NAME Slurm.job_array_smoke
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/slurm_job_array_smoke.sh)
set_tests_properties(Slurm.job_array_smoke PROPERTIES FIXTURES_REQUIRED slurm TIMEOUT 120
                     ENVIRONMENT "${slurm_test_env}" SKIP_RETURN_CODE 77 LABELS slurm)
# 60-95 s: Slurm's time limits are whole minutes, checked every 30 s. Label
# slow, so that `ctest -LE slow` leaves it out.
add_test(NAME Slurm.time_limit
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/slurm_time_limit.sh)
set_tests_properties(Slurm.time_limit PROPERTIES FIXTURES_REQUIRED slurm TIMEOUT 200
                     ENVIRONMENT "${slurm_test_env}" SKIP_RETURN_CODE 77 LABELS "slurm;slow")
