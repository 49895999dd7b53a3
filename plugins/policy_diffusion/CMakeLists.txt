# Diffusion Policy: the algorithm core without libtorch (noise schedule, DDIM
# sampler, the UMI relative representation). The network, training and the
# inference node build on it.
add_library(amflow_diffusion_core STATIC src/ddim.cpp src/relative_pose.cpp)
add_library(amflow::diffusion_core ALIAS amflow_diffusion_core)
target_include_directories(amflow_diffusion_core PUBLIC include)
target_link_libraries(amflow_diffusion_core PUBLIC amflow::sdk)
set_target_properties(amflow_diffusion_core PROPERTIES POSITION_INDEPENDENT_CODE ON)

if(AMFLOW_BUILD_TESTS)
  add_executable(test_policy_diffusion tests/test_ddim.cpp tests/test_relative_pose.cpp)
  target_link_libraries(test_policy_diffusion PRIVATE amflow_diffusion_core GTest::gtest_main)
  gtest_discover_tests(test_policy_diffusion TEST_PREFIX "policy_diffusion.")
endif()
