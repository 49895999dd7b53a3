# Checks cmake/amflow_build_info.cmake (ctest build_info_script):
#   - in the source checkout: the commit is `git rev-parse HEAD`, the dirty
#     flag what `git status --porcelain --untracked-files=no` says;
#   - in a folder that is no checkout's top (a tarball unpacked in the build
#     tree, itself inside a checkout), or without git: "unknown";
#   - run again with nothing changed, the file is not rewritten.
# -DSOURCE_DIR=<checkout> -DWORK_DIR=<scratch> [-DGIT_EXECUTABLE=...]
set(script "${SOURCE_DIR}/cmake/amflow_build_info.cmake")
set(template "${SOURCE_DIR}/cmake/build_info.cpp.in")
file(REMOVE_RECURSE "${WORK_DIR}")
file(MAKE_DIRECTORY "${WORK_DIR}/tarball")

function(generate src out git)
  execute_process(
    COMMAND "${CMAKE_COMMAND}" -DSOURCE_DIR=${src} -DOUTPUT=${out} -DTEMPLATE=${template}
            -DVERSION=9.8.7 "-DCOMPILER=GNU 12.2.0" -DBUILD_TYPE=Release -DGIT_EXECUTABLE=${git}
            -P "${script}"
    RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "amflow_build_info.cmake failed (${rc}) for ${src}")
  endif()
endfunction()

function(expect file what)
  file(READ "${file}" text)
  string(FIND "${text}" "${what}" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "${file} lacks '${what}':\n${text}")
  endif()
endfunction()

# Outside a checkout, and without git at all.
generate("${WORK_DIR}/tarball" "${WORK_DIR}/tarball.cpp" "${GIT_EXECUTABLE}")
expect("${WORK_DIR}/tarball.cpp" "kBuildCommit = \"unknown\"")
expect("${WORK_DIR}/tarball.cpp" "kBuildDirty = \"unknown\"")
expect("${WORK_DIR}/tarball.cpp" "kBuildVersion = \"9.8.7\"")
generate("${SOURCE_DIR}" "${WORK_DIR}/nogit.cpp" "")
expect("${WORK_DIR}/nogit.cpp" "kBuildCommit = \"unknown\"")

if(NOT GIT_EXECUTABLE)
  message(STATUS "no git: the checkout case is not checked")
  return()
endif()
execute_process(COMMAND "${GIT_EXECUTABLE}" -C "${SOURCE_DIR}" rev-parse HEAD
  RESULT_VARIABLE rc OUTPUT_VARIABLE head OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT rc EQUAL 0)
  message(STATUS "${SOURCE_DIR} is no git checkout: the checkout case is not checked")
  return()
endif()
execute_process(COMMAND "${GIT_EXECUTABLE}" -C "${SOURCE_DIR}" status --porcelain
                        --untracked-files=no
  OUTPUT_VARIABLE status)
if(status STREQUAL "")
  set(dirty false)
else()
  set(dirty true)
endif()
set(out "${WORK_DIR}/checkout.cpp")
generate("${SOURCE_DIR}" "${out}" "${GIT_EXECUTABLE}")
expect("${out}" "kBuildCommit = \"${head}\"")
expect("${out}" "kBuildDirty = \"${dirty}\"")

# Unchanged: not rewritten (its old time stays).
execute_process(COMMAND touch -d "2001-02-03 12:00:00" "${out}")
generate("${SOURCE_DIR}" "${out}" "${GIT_EXECUTABLE}")
file(TIMESTAMP "${out}" t "%Y-%m-%d" UTC)
if(NOT t STREQUAL "2001-02-03")
  message(FATAL_ERROR "${out} was rewritten with the same content (time ${t})")
endif()
message(STATUS "build info: commit ${head}, dirty ${dirty}")
