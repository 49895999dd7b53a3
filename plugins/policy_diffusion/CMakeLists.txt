# Diffusion Policy, so that libtorch stays in two files:
#   amflow_diffusion_core   noise schedule, DDIM sampler, UMI relative representation,
#                           colour augmentation (no torch)
#   amflow_demo_dataset     HDF5 demonstration datasets (no torch)
#   amflow_umi_import       UMI's zarr stores into the dataset
#   amflow_policy_torch     the networks, checkpoints and inference (torch_policy.cpp)
#   amflow_policy_train     training (torch_train.cpp)
#   plugin policy_diffusion the diffusion_policy node
#   plugin policy_tools     the demo_recorder node and the commands `amflow train` and
#                           `amflow import` it contributes to the CLI (src/commands/)
find_package(Torch REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C CXX)

find_package(ZLIB REQUIRED)
add_library(amflow_diffusion_core STATIC src/archive_check.cpp src/augment.cpp src/ddim.cpp
  src/relative_pose.cpp src/representation.cpp)
add_library(amflow::diffusion_core ALIAS amflow_diffusion_core)
target_include_directories(amflow_diffusion_core PUBLIC include)
target_link_libraries(amflow_diffusion_core PUBLIC amflow::sdk PRIVATE ZLIB::ZLIB)
set_target_properties(amflow_diffusion_core PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_library(amflow_demo_dataset STATIC src/dataset_hdf5.cpp src/hdf5_undo.cpp)
target_include_directories(amflow_demo_dataset PUBLIC include)
# The C++ API needs the C library too (hdf5_cpp does not pull it in here).
target_link_libraries(amflow_demo_dataset PRIVATE amflow::sdk hdf5::hdf5_cpp hdf5::hdf5 ZLIB::ZLIB
  nlohmann_json::nlohmann_json)
set_target_properties(amflow_demo_dataset PROPERTIES POSITION_INDEPENDENT_CODE ON)

# UMI's zarr replay buffers in (umi_import.hpp): libjxl for the images,
# Blosc for the arrays, libzip for zipped stores.
find_package(PkgConfig REQUIRED)
pkg_check_modules(JXL REQUIRED IMPORTED_TARGET libjxl)
pkg_check_modules(LIBZIP REQUIRED IMPORTED_TARGET libzip)
pkg_check_modules(BLOSC REQUIRED IMPORTED_TARGET blosc)
add_library(amflow_umi_import STATIC src/umi_import.cpp)
target_link_libraries(amflow_umi_import PUBLIC amflow_demo_dataset PRIVATE amflow::sdk
  nlohmann_json::nlohmann_json PkgConfig::JXL PkgConfig::LIBZIP PkgConfig::BLOSC ZLIB::ZLIB)
set_target_properties(amflow_umi_import PROPERTIES POSITION_INDEPENDENT_CODE ON)

# The inference-time U-Net (src/native_unet.hpp) needs no torch: its kernel
# is built twice, for AVX2+FMA and for any x86-64, and picked at run time.
add_library(amflow_policy_torch STATIC src/torch_policy.cpp src/native_unet.cpp
  src/native_gemm.cpp src/native_gemm_avx2.cpp src/native_gemm_generic.cpp)
set_source_files_properties(src/native_gemm_avx2.cpp src/native_gemm_generic.cpp
  PROPERTIES COMPILE_OPTIONS -O3)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64|i.86")
  set_property(SOURCE src/native_gemm_avx2.cpp APPEND PROPERTY COMPILE_OPTIONS -mavx2 -mfma)
endif()
target_link_libraries(amflow_policy_torch PUBLIC amflow_diffusion_core PRIVATE ${TORCH_LIBRARIES})
# Training: apart from inference, so that the main job does not build it.
add_library(amflow_policy_train STATIC src/torch_train.cpp src/train_config.cpp)
target_link_libraries(amflow_policy_train PUBLIC amflow_policy_torch amflow_demo_dataset
  PRIVATE ${TORCH_LIBRARIES} yaml-cpp)
foreach(t amflow_policy_torch amflow_policy_train)
  # Torch's exported flags (-D_GLIBCXX_USE_CXX11_ABI=1 etc.) only where torch is included.
  target_compile_options(${t} PRIVATE -Wno-unused-parameter)
  set_target_properties(${t} PROPERTIES POSITION_INDEPENDENT_CODE ON
    CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
endforeach()

# The fuzz build (fuzz/) needs the readers only: the libraries above.
if(AMFLOW_FUZZ)
  return()
endif()

# Two plugins. policy_diffusion: the inference node, what a robot (and the
# main job) loads. policy_tools: the demonstration recorder and the commands
# `amflow train` and `amflow import` (amflow loads the plugin and calls them,
# so the amflow executable itself never links libtorch).
amflow_add_plugin(policy_diffusion SOURCES src/nodes/policy_nodes.cpp LINK amflow_policy_torch)
amflow_add_plugin(policy_tools SOURCES src/nodes/demo_recorder.cpp src/commands/train_command.cpp
  src/commands/import_command.cpp
  LINK amflow_policy_train amflow_umi_import CLI11::CLI11)
foreach(t amflow_policy_diffusion amflow_policy_tools)
  target_link_options(${t} PRIVATE "LINKER:--exclude-libs,ALL")
endforeach()
# Where the installed pipelines (share/amflow/pipelines) look for it:
# ../plugins/policy_diffusion/checkpoints, as in the source tree.
install(FILES checkpoints/handheld_indoor.pt
  DESTINATION ${AMFLOW_DATA_INSTALL_DIR}/plugins/policy_diffusion/checkpoints OPTIONAL)

if(AMFLOW_BUILD_TESTS)
  add_executable(test_policy_diffusion tests/test_augment.cpp tests/test_ddim.cpp tests/test_relative_pose.cpp
    tests/test_representation.cpp)
  target_link_libraries(test_policy_diffusion PRIVATE amflow_diffusion_core GTest::gtest_main)
  gtest_discover_tests(test_policy_diffusion TEST_PREFIX "policy_diffusion.")

  add_executable(test_policy_dataset tests/test_dataset.cpp tests/test_dataset_crash.cpp
    tests/test_umi_import.cpp)
  target_include_directories(test_policy_dataset PRIVATE src)
  target_link_libraries(test_policy_dataset PRIVATE amflow_demo_dataset amflow_umi_import amflow_diffusion_core
    hdf5::hdf5_cpp hdf5::hdf5 nlohmann_json::nlohmann_json GTest::gtest_main)
  target_compile_definitions(test_policy_dataset PRIVATE AMFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(test_policy_dataset TEST_PREFIX "policy_diffusion.")

  add_executable(test_policy_model tests/test_model.cpp tests/test_archive_check.cpp
    tests/test_native_unet.cpp)
  target_include_directories(test_policy_model PRIVATE src)
  target_link_libraries(test_policy_model PRIVATE amflow_policy_train ZLIB::ZLIB GTest::gtest_main)
  target_compile_definitions(test_policy_model PRIVATE AMFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(test_policy_model TEST_PREFIX "policy_diffusion." DISCOVERY_TIMEOUT 30)

  # Not linked with libtorch (see tests/make_test_checkpoints.cpp).
  add_executable(make_test_checkpoints tests/make_test_checkpoints.cpp)
  target_link_libraries(make_test_checkpoints PRIVATE amflow_policy_train)
  add_executable(test_policy_node tests/test_policy_node.cpp)
  target_include_directories(test_policy_node PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_link_libraries(test_policy_node PRIVATE amflow_framework amflow_demo_dataset amflow_diffusion_core
    GTest::gtest_main)
  add_dependencies(test_policy_node make_test_checkpoints)
  target_compile_definitions(test_policy_node PRIVATE
    AMFLOW_MAKE_TEST_CHECKPOINTS="$<TARGET_FILE:make_test_checkpoints>"
    AMFLOW_TEST_PLUGIN_DIR="${CMAKE_BINARY_DIR}/tests/plugins"
    AMFLOW_BUILD_PLUGIN_DIR="${AMFLOW_PLUGIN_OUTPUT_DIR}"
    AMFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(test_policy_node amflow_policy_diffusion amflow_policy_tools amflow_sim_mujoco
    amflow_task_peg)
  gtest_discover_tests(test_policy_node TEST_PREFIX "policy_diffusion." DISCOVERY_TIMEOUT 30)
endif()

if(AMFLOW_BUILD_BENCHMARKS)
  add_executable(bench_policy benchmarks/bench_policy.cpp)
  target_link_libraries(bench_policy PRIVATE amflow_policy_train benchmark::benchmark)
  target_compile_definitions(bench_policy PRIVATE
    AMFLOW_POLICY_DEFAULT_CHECKPOINT="${CMAKE_CURRENT_SOURCE_DIR}/checkpoints/handheld_indoor.pt")
endif()
