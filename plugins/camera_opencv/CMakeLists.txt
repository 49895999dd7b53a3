# A camera driver: V4L2/UVC cameras and video files through OpenCV's
# VideoCapture (docs/ros.md, "Camera driver").
#   amflow_camera_core     FrameSource: open, check, decode, crop, resize (OpenCV)
#   amflow-camera-capture  the capture process over it (lib/amflow/, beside plugins/)
#   plugin camera_opencv   the `camera` node, which talks to that process and
#                          does not link OpenCV
# Why a process: libopencv_core pulls in libGLX, and a plugin that brings it
# in before sim_mujoco's libraries load makes MuJoCo's gladLoadGL fail (the
# OSMesa cameras no longer render; src/capture_protocol.hpp).
# tests/test_camera_pipelines.cpp checks the simulator's camera beside this
# node in both load orders.
# Debian's libopencv-*-dev modules ship no CMake package (that is
# libopencv-dev, every module): headers and libraries found directly.
find_path(AMFLOW_OPENCV_INCLUDE_DIR opencv2/videoio.hpp PATH_SUFFIXES opencv4 REQUIRED)
foreach(m videoio imgproc core)
  find_library(AMFLOW_OPENCV_${m} opencv_${m} REQUIRED)
endforeach()

add_library(amflow_camera_core STATIC src/frame_source.cpp)
target_include_directories(amflow_camera_core PUBLIC include)
target_include_directories(amflow_camera_core SYSTEM PRIVATE ${AMFLOW_OPENCV_INCLUDE_DIR})
target_link_libraries(amflow_camera_core PRIVATE ${AMFLOW_OPENCV_videoio} ${AMFLOW_OPENCV_imgproc}
  ${AMFLOW_OPENCV_core})
set_target_properties(amflow_camera_core PROPERTIES POSITION_INDEPENDENT_CODE ON
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)

add_executable(amflow_camera_capture src/capture_main.cpp)
target_link_libraries(amflow_camera_capture PRIVATE amflow_camera_core)
set_target_properties(amflow_camera_capture PROPERTIES OUTPUT_NAME amflow-camera-capture
  RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib/amflow)
install(TARGETS amflow_camera_capture RUNTIME DESTINATION ${CMAKE_INSTALL_LIBDIR}/amflow)

# The node: the header's plain types only (no OpenCV), the process beside it.
amflow_add_plugin(camera_opencv SOURCES src/camera_node.cpp src/capture_process.cpp
  LINK Threads::Threads ${CMAKE_DL_LIBS})
target_include_directories(amflow_camera_opencv PRIVATE include)
add_dependencies(amflow_camera_opencv amflow_camera_capture)

if(AMFLOW_BUILD_TESTS)
  # FrameSource on files that ffmpeg (not OpenCV) wrote: pixels, crop, timestamps, errors.
  add_executable(test_camera_source tests/test_frame_source.cpp)
  target_link_libraries(test_camera_source PRIVATE amflow_camera_core GTest::gtest_main)
  gtest_discover_tests(test_camera_source TEST_PREFIX "camera_opencv." DISCOVERY_TIMEOUT 30)

  # The node through the real loader and engine, beside the simulator's camera.
  add_executable(test_camera_pipelines tests/test_camera_pipelines.cpp)
  target_include_directories(test_camera_pipelines PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_link_libraries(test_camera_pipelines PRIVATE amflow_framework GTest::gtest_main)
  target_compile_definitions(test_camera_pipelines PRIVATE
    AMFLOW_TEST_PLUGIN_DIR="${CMAKE_BINARY_DIR}/tests/plugins"
    AMFLOW_BUILD_PLUGIN_DIR="${AMFLOW_PLUGIN_OUTPUT_DIR}"
    AMFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(test_camera_pipelines amflow_camera_opencv amflow_testkit)
  if(TARGET amflow_sim_mujoco)
    add_dependencies(test_camera_pipelines amflow_sim_mujoco)
  endif()
  gtest_discover_tests(test_camera_pipelines TEST_PREFIX "camera_opencv." DISCOVERY_TIMEOUT 30)
endif()

if(AMFLOW_BUILD_BENCHMARKS)
  add_executable(bench_camera benchmarks/bench_camera.cpp)
  target_link_libraries(bench_camera PRIVATE amflow_camera_core benchmark::benchmark)
endif()
