# The engine: pipelines, plugin loading, executors, run records.

# The build's identity (version, commit, dirty flag, compiler, build type),
# written at build time, not configure time: a commit or an edit since the
# last cmake run is seen. The file is rewritten only when its text changes.
find_package(Git QUIET)
set(AMFLOW_BUILD_INFO_CPP ${CMAKE_CURRENT_BINARY_DIR}/generated/build_info.cpp)
add_custom_target(amflow_build_info
  COMMAND ${CMAKE_COMMAND}
    -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
    -DOUTPUT=${AMFLOW_BUILD_INFO_CPP}
    -DTEMPLATE=${PROJECT_SOURCE_DIR}/cmake/build_info.cpp.in
    -DVERSION=${amflow_VERSION}
    "-DCOMPILER=${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}"
    -DBUILD_TYPE=$<CONFIG>
    -DGIT_EXECUTABLE=${GIT_EXECUTABLE}
    -P ${PROJECT_SOURCE_DIR}/cmake/amflow_build_info.cmake
  BYPRODUCTS ${AMFLOW_BUILD_INFO_CPP}
  VERBATIM)

# The framework's layers, lowest first; each folder is a static library that
# links only the layers below it (docs/plugins.md; tests/check_layers.py
# fails a build whose sources include a higher layer's header):
#   load     located YAML, layers (include, variant, --set), the schema
#   resolve  plugins and their index, types, parameters, edges, faults, order
#   engine   nodes, ports, executors (sim, realtime), fault injection
#   record   the run folder, run.db, provenance, the built-in sinks (video)
#   session  RunSession: one run, from the pipeline to the exit status
#   compare  plans, executors (local, Slurm), paired statistics, reports
#   cli      the `amflow` command, one file per command
add_subdirectory(load)
add_subdirectory(resolve)
add_subdirectory(engine)
add_subdirectory(record)
add_subdirectory(session)
add_subdirectory(compare)

# Every layer: what tests, benchmarks and the fuzz targets link.
add_library(amflow_framework INTERFACE)
add_library(amflow::framework ALIAS amflow_framework)
target_link_libraries(amflow_framework INTERFACE amflow_compare amflow_session amflow_record
  amflow_engine amflow_resolve amflow_load)

# The fuzz build (fuzz/) needs the library only.
if(AMFLOW_FUZZ)
  return()
endif()

# The episode video's writer (`amflow run --video`): a process of its own that
# composes and encodes the frames amflow streams to it with OpenCV's
# VideoWriter (src/video_protocol.hpp says why OpenCV stays out of amflow's
# process). Debian's per-module -dev packages (core, imgproc, videoio) ship
# headers and libraries but no CMake package (that is libopencv-dev, with
# every module).
find_path(AMFLOW_OPENCV_INCLUDE_DIR opencv2/videoio.hpp PATH_SUFFIXES opencv4 REQUIRED)
foreach(m core imgproc videoio)
  find_library(AMFLOW_OPENCV_${m} opencv_${m} REQUIRED)
endforeach()
set(AMFLOW_OPENCV_LIBRARIES ${AMFLOW_OPENCV_videoio} ${AMFLOW_OPENCV_imgproc} ${AMFLOW_OPENCV_core}
  CACHE INTERNAL "")
add_executable(amflow_video_writer video/amflow_video_writer.cpp)
target_include_directories(amflow_video_writer SYSTEM PRIVATE ${AMFLOW_OPENCV_INCLUDE_DIR})
target_link_libraries(amflow_video_writer PRIVATE nlohmann_json::nlohmann_json
  ${AMFLOW_OPENCV_LIBRARIES})
set_target_properties(amflow_video_writer PROPERTIES OUTPUT_NAME amflow-video-writer
  RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib/amflow)
install(TARGETS amflow_video_writer RUNTIME DESTINATION ${CMAKE_INSTALL_LIBDIR}/amflow)

add_subdirectory(cli)
# The scripts the CLI runs, in build/share/amflow as in <prefix>/share/amflow
# (copied again whenever they change).
set(AMFLOW_SCRIPTS report.py paper_table.py tum_ate.py)
foreach(f IN LISTS AMFLOW_SCRIPTS)
  configure_file(${PROJECT_SOURCE_DIR}/share/${f} ${CMAKE_BINARY_DIR}/${AMFLOW_DATA_INSTALL_DIR}/${f}
    COPYONLY)
  install(PROGRAMS ${PROJECT_SOURCE_DIR}/share/${f} DESTINATION ${AMFLOW_DATA_INSTALL_DIR})
endforeach()
