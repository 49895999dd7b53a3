# libFuzzer targets of amflow's input readers (docs/reliability.md, "Fuzzing").
# Configured by scripts/fuzz.sh (-DAMFLOW_FUZZ=ON, clang): everything in this
# build is instrumented (cmake/AmflowFuzzFlags.cmake); the targets link
# libFuzzer's main.
#
# In the ordinary build (gcc, tests on) the same target sources are linked
# with replay_main.cpp instead, and a ctest per target replays the committed
# corpus and fuzz/regressions/<target>/ (inputs that once crashed).

# target -> the libraries its reader lives in
set(AMFLOW_FUZZ_TARGETS fuzz_pipeline fuzz_cpuinfo fuzz_compare_files fuzz_cloud fuzz_demos
  fuzz_policy_config fuzz_checkpoint fuzz_umi)
set(fuzz_pipeline_LINK amflow_framework)
set(fuzz_cpuinfo_LINK amflow_framework)
set(fuzz_compare_files_LINK amflow_framework)
set(fuzz_cloud_LINK amflow_cloud_io)  # only with PCL (plugins/pcl_io)
set(fuzz_demos_LINK amflow_demo_dataset)
set(fuzz_policy_config_LINK amflow_policy_train)
set(fuzz_checkpoint_LINK amflow_policy_torch)
set(fuzz_umi_LINK amflow_umi_import)

if(NOT AMFLOW_FUZZ)
  foreach(t IN LISTS AMFLOW_FUZZ_TARGETS)
    if(NOT TARGET ${${t}_LINK})
      continue()  # its plugin is switched off
    endif()
    add_executable(replay_${t} targets/${t}.cpp replay_main.cpp)
    target_include_directories(replay_${t} PRIVATE targets)
    target_link_libraries(replay_${t} PRIVATE ${${t}_LINK})
    add_test(NAME fuzz_regressions.${t}
      COMMAND replay_${t} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${t}
        ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${t})
  endforeach()
  if(TARGET replay_fuzz_pipeline)
    target_compile_definitions(replay_fuzz_pipeline PRIVATE
      AMFLOW_FUZZ_PLUGIN_DIR="${AMFLOW_PLUGIN_OUTPUT_DIR}")
    add_dependencies(replay_fuzz_pipeline amflow_basic)
  endif()
  return()
endif()

# libtorch 1.13's headers do not compile with clang 14 in C++20 (std::vector's
# constexpr members need c10::IValue complete where the headers have it only
# declared); the torch files are C++17 code, so build them as C++17 here.
# (A later -std wins: source-file options come after CMake's -std=c++20.)
set(torch_dir ${PROJECT_SOURCE_DIR}/plugins/policy_diffusion/src)
set_source_files_properties(${torch_dir}/torch_policy.cpp ${torch_dir}/torch_train.cpp
  ${torch_dir}/train_config.cpp TARGET_DIRECTORY amflow_policy_torch PROPERTIES COMPILE_OPTIONS -std=c++17)

function(amflow_add_fuzzer name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LINK" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_include_directories(${name} PRIVATE targets)
  target_link_libraries(${name} PRIVATE ${ARG_LINK})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  list(APPEND AMFLOW_FUZZERS ${name})
  set(AMFLOW_FUZZERS ${AMFLOW_FUZZERS} PARENT_SCOPE)
endfunction()

foreach(t IN LISTS AMFLOW_FUZZ_TARGETS)
  if(NOT TARGET ${${t}_LINK})
    message(STATUS "fuzz: ${t} skipped (${${t}_LINK} not built)")
    continue()
  endif()
  amflow_add_fuzzer(${t} SOURCES targets/${t}.cpp LINK ${${t}_LINK})
endforeach()
target_compile_definitions(fuzz_pipeline PRIVATE
  AMFLOW_FUZZ_PLUGIN_DIR="${AMFLOW_PLUGIN_OUTPUT_DIR}")
# The basic plugin (instrumented too) resolves libFuzzer's coverage symbols
# against the executable's.
set_target_properties(fuzz_pipeline PROPERTIES ENABLE_EXPORTS ON)
add_dependencies(fuzz_pipeline amflow_basic)


# Writes the binary seeds of fuzz/corpus (a demo file by amflow's own writer,
# a tiny checkpoint, small PLY and PCD clouds): scripts/fuzz.sh seeds.
add_executable(fuzz_make_seeds make_seeds.cpp)
target_link_libraries(fuzz_make_seeds PRIVATE amflow_demo_dataset amflow_policy_train)
if(TARGET amflow_cloud_io)
  target_link_libraries(fuzz_make_seeds PRIVATE amflow_cloud_io)
  target_compile_definitions(fuzz_make_seeds PRIVATE AMFLOW_HAVE_CLOUD_IO=1)
endif()

add_custom_target(fuzzers DEPENDS ${AMFLOW_FUZZERS})
