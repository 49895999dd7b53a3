cmake_minimum_required(VERSION 3.25)
# C is needed by HDF5.
project(amflow VERSION 0.1.0 LANGUAGES C CXX)

# The default build type's debug information as line tables only (-g1):
# backtraces and profiles keep their functions, files and lines, and the
# Eigen- and libtorch-heavy files compile in about half the time of -g
# (scan_matcher.cpp 26 s against 50 s, torch_policy.cpp 36 s against 59 s,
# on this project's 2-core machine). Only where the flags are CMake's
# defaults: flags given on the command line stay; -DCMAKE_BUILD_TYPE=Debug
# for local variables.
foreach(lang C CXX)
  if(CMAKE_${lang}_FLAGS_RELWITHDEBINFO STREQUAL "-O2 -g -DNDEBUG")
    set(CMAKE_${lang}_FLAGS_RELWITHDEBINFO "-O2 -g1 -DNDEBUG")
  endif()
endforeach()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(AMFLOW_BUILD_TESTS "Build the tests" ON)
option(AMFLOW_BUILD_BENCHMARKS "Build the benchmarks" ON)
option(AMFLOW_WERROR "Treat warnings as errors (CI)" OFF)
# libFuzzer targets of the input readers (fuzz/, docs/reliability.md): needs
# clang; builds only the targets and the libraries they need, instrumented.
option(AMFLOW_FUZZ "Build only the fuzz targets (clang, -fsanitize=fuzzer,address,undefined)" OFF)
if(AMFLOW_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "AMFLOW_FUZZ needs clang (-DCMAKE_CXX_COMPILER=clang++ "
      "-DCMAKE_C_COMPILER=clang); scripts/fuzz.sh configures it")
  endif()
  set(AMFLOW_BUILD_TESTS OFF CACHE BOOL "" FORCE)
  set(AMFLOW_BUILD_BENCHMARKS OFF CACHE BOOL "" FORCE)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_C_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

include(GNUInstallDirs)
list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")

# Everything lands in one tree so the engine finds the plugins it was built with.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bin")
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/lib")
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/lib")
set(AMFLOW_PLUGIN_INSTALL_DIR "${CMAKE_INSTALL_LIBDIR}/amflow/plugins")
set(AMFLOW_PLUGIN_OUTPUT_DIR "${CMAKE_BINARY_DIR}/lib/amflow/plugins")
set(AMFLOW_DATA_INSTALL_DIR "${CMAKE_INSTALL_DATADIR}/amflow")

add_compile_options(-Wall -Wextra -Wpedantic)
if(AMFLOW_WERROR)
  add_compile_options(-Werror)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(Boost 1.74 REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)  # SHA-256 of plugins and checkpoints
find_package(Threads REQUIRED)
if(AMFLOW_BUILD_TESTS)
  find_package(GTest REQUIRED)
  include(GoogleTest)
  enable_testing()
endif()
if(AMFLOW_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

include(AmflowPlugin)

if(AMFLOW_FUZZ)
  include(AmflowFuzzFlags)
endif()

add_subdirectory(sdk)
add_subdirectory(framework)

if(AMFLOW_BUILD_TESTS OR AMFLOW_BUILD_BENCHMARKS)
  # Heap-allocation counting for "never allocates" tests and benchmarks: an
  # object library, so that its operator new replacement is always linked.
  add_library(amflow_alloc_counter OBJECT tests/support/alloc_counter.cpp)
  target_include_directories(amflow_alloc_counter PUBLIC tests/support)
endif()

# Plugins: each can be switched off with -DAMFLOW_PLUGIN_<name>=OFF.
# pcl_io (optional: needs PCL) before estimator_lio, whose real-scan test reads through it.
set(AMFLOW_PLUGINS basic common_arm common_task common_control sim_mujoco task_peg controller_wbmpc controller_ik
  estimator_mocap pcl_io estimator_lio eval_odometry policy_diffusion camera_opencv)
if(AMFLOW_FUZZ)
  # The plugins whose readers are fuzzed, and `basic` to resolve pipelines against.
  set(AMFLOW_PLUGINS basic pcl_io policy_diffusion)
endif()
# ros_bridge (optional: needs Debian's ROS 1 packages; skipped without them).
if(NOT AMFLOW_FUZZ)
  list(APPEND AMFLOW_PLUGINS ros_bridge)
endif()
foreach(p IN LISTS AMFLOW_PLUGINS)
  option(AMFLOW_PLUGIN_${p} "Build plugin ${p}" ON)
  if(AMFLOW_PLUGIN_${p})
    add_subdirectory(plugins/${p})
  endif()
endforeach()
if(AMFLOW_FUZZ)
  add_subdirectory(fuzz)
  return()
endif()

# The plugin index, lib/amflow/plugins/index.json (plugin_index.hpp): what
# each plugin offers, written after the plugins so that `amflow --help`, the
# sinks' flags and the search for a node type load no plugin. A build of
# some targets only (`--target main_job`) leaves it out or stale; amflow then
# loads the plugins whose entries are stale and rewrites it itself.
get_property(AMFLOW_PLUGIN_TARGETS GLOBAL PROPERTY AMFLOW_PLUGIN_TARGETS)
add_custom_command(OUTPUT ${AMFLOW_PLUGIN_OUTPUT_DIR}/index.json
  COMMAND ${CMAKE_COMMAND} -E env --unset=AMFLOW_PLUGIN_PATH $<TARGET_FILE:amflow> plugins
    --write-index
  DEPENDS amflow ${AMFLOW_PLUGIN_TARGETS}
  COMMENT "Writing the plugin index lib/amflow/plugins/index.json"
  VERBATIM)
add_custom_target(amflow_plugin_index ALL DEPENDS ${AMFLOW_PLUGIN_OUTPUT_DIR}/index.json)

# `main_job`: the amflow command and the plugins that the main job's
# pipeline and the file it includes name, read from the YAML so that the
# list cannot drift. scripts/quickstart.sh builds only this.
set(AMFLOW_MAIN_JOB_PIPELINES pipelines/peg_in_hole_outdoor.yaml pipelines/peg_in_hole_indoor.yaml)
add_custom_target(main_job)
add_dependencies(main_job amflow)
foreach(f IN LISTS AMFLOW_MAIN_JOB_PIPELINES)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${f})
  file(STRINGS ${CMAKE_CURRENT_SOURCE_DIR}/${f} line REGEX "^plugins: *\\[")
  string(REGEX REPLACE "^plugins: *\\[([^]]*)\\].*" "\\1" names "${line}")
  string(REPLACE "," ";" names "${names}")
  foreach(p IN LISTS names)
    string(STRIP "${p}" p)
    if(NOT TARGET amflow_${p})
      message(FATAL_ERROR "${f} names plugin '${p}', which this build does not have")
    endif()
    add_dependencies(main_job amflow_${p})
  endforeach()
endforeach()

if(AMFLOW_BUILD_TESTS)
  add_subdirectory(tests)
  add_subdirectory(fuzz)  # the fuzz targets' regression replays (gcc-built)
endif()
if(AMFLOW_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()

# Install: the SDK headers, the engine, the plugins, the pipelines, and a CMake
# package so that out-of-tree plugins can do find_package(amflow).
include(CMakePackageConfigHelpers)
install(DIRECTORY sdk/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS amflow_sdk EXPORT amflowTargets)
install(EXPORT amflowTargets NAMESPACE amflow:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/amflow)
configure_package_config_file(cmake/amflowConfig.cmake.in
  ${CMAKE_BINARY_DIR}/amflowConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/amflow
  PATH_VARS AMFLOW_PLUGIN_INSTALL_DIR)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/amflowConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/amflowConfig.cmake ${CMAKE_BINARY_DIR}/amflowConfigVersion.cmake
  cmake/AmflowPlugin.cmake DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/amflow)
install(DIRECTORY pipelines/ DESTINATION ${AMFLOW_DATA_INSTALL_DIR}/pipelines)
# Last, once amflow and every plugin are installed: the installed plugins'
# index, written by the installed amflow (a prefix that is not writable
# later still has one).
install(CODE "
  execute_process(COMMAND \${CMAKE_COMMAND} -E env --unset=AMFLOW_PLUGIN_PATH
    \"\$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_BINDIR}/amflow\" plugins --write-index
    RESULT_VARIABLE amflow_index_rc)
  if(NOT amflow_index_rc EQUAL 0)
    message(WARNING \"amflow plugins --write-index failed (\${amflow_index_rc}): amflow will load \"
      \"every plugin to list them\")
  endif()")
