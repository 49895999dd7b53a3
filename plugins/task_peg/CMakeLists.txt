# The peg-in-hole task: scripted reference source and evaluation node.
add_library(amflow_task_peg_core STATIC src/scripted_insertion.cpp src/human_demo.cpp)
target_include_directories(amflow_task_peg_core PUBLIC src)
target_link_libraries(amflow_task_peg_core PUBLIC amflow::sdk)
set_target_properties(amflow_task_peg_core PROPERTIES POSITION_INDEPENDENT_CODE ON)

amflow_add_plugin(task_peg SOURCES src/task_nodes.cpp
  LINK amflow_task_peg_core amflow::common_task amflow::common_arm)
target_link_options(amflow_task_peg PRIVATE "LINKER:--exclude-libs,ALL")

if(AMFLOW_BUILD_TESTS)
  add_executable(test_task_peg tests/test_scripted_insertion.cpp tests/test_human_demo.cpp)
  target_link_libraries(test_task_peg PRIVATE amflow_task_peg_core amflow::common_task GTest::gtest_main)
  gtest_discover_tests(test_task_peg TEST_PREFIX "task_peg.")
endif()
