# Point cloud files through PCL (PCD and PLY): the reader and writer library
# amflow_cloud_io, and the pcl_io plugin's `pcd_writer` node. Optional: built
# only when Debian's PCL is installed (libpcl-dev, in install_deps.sh's `all`
# set, not in `main`); without it the plugin, the real-scan test and the
# cloud fuzz target are skipped.
#
# Only common and io: PCL's config still finds VTK for io (libpcl_io links
# it), which adds about 4 s to a first configure on this project's machine.
find_package(PCL 1.13 QUIET COMPONENTS common io)
if(NOT PCL_FOUND)
  message(STATUS "pcl_io: PCL 1.13 not found (apt install libpcl-dev): plugin, real-scan test "
    "and fuzz_cloud skipped")
  return()
endif()
message(STATUS "pcl_io: PCL ${PCL_VERSION}")

# PCL stays private: the header needs only Eigen, so that the test and fuzz
# target that read clouds compile no PCL header.
add_library(amflow_cloud_io STATIC src/cloud_io.cpp)
target_include_directories(amflow_cloud_io PUBLIC include)
target_link_libraries(amflow_cloud_io PUBLIC Eigen3::Eigen PRIVATE amflow::sdk pcl_io pcl_common)
target_compile_definitions(amflow_cloud_io PRIVATE ${PCL_DEFINITIONS})
set_target_properties(amflow_cloud_io PROPERTIES POSITION_INDEPENDENT_CODE ON)
if(AMFLOW_FUZZ)
  return()
endif()

amflow_add_plugin(pcl_io SOURCES src/pcd_writer.cpp LINK amflow_cloud_io)

if(AMFLOW_BUILD_TESTS)
  add_executable(test_cloud_io tests/test_cloud_io.cpp)
  target_link_libraries(test_cloud_io PRIVATE amflow_cloud_io GTest::gtest_main)
  gtest_discover_tests(test_cloud_io TEST_PREFIX "pcl_io." DISCOVERY_TIMEOUT 30)
endif()
