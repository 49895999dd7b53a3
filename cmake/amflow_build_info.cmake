# Writes the build's identity into a C++ file, at build time (the target
# amflow_build_info runs it on every build):
#   cmake -DSOURCE_DIR=... -DOUTPUT=....cpp -DTEMPLATE=build_info.cpp.in
#         -DVERSION=0.1.0 -DCOMPILER="GNU 12.2.0" -DBUILD_TYPE=... [-DGIT_EXECUTABLE=...]
#         -P amflow_build_info.cmake
# The commit is SOURCE_DIR's HEAD and "dirty" says whether tracked files
# differ from it, when SOURCE_DIR is the top of a git checkout; otherwise (a
# tarball, no git) both are "unknown". configure_file rewrites OUTPUT only
# when its text changes, so a build at the same commit recompiles nothing.
set(AMFLOW_VERSION "${VERSION}")
set(AMFLOW_COMPILER "${COMPILER}")
set(AMFLOW_BUILD_TYPE "${BUILD_TYPE}")
set(AMFLOW_COMMIT "unknown")
set(AMFLOW_DIRTY "unknown")

if(GIT_EXECUTABLE AND EXISTS "${GIT_EXECUTABLE}")
  execute_process(
    COMMAND "${GIT_EXECUTABLE}" -C "${SOURCE_DIR}" rev-parse --show-toplevel HEAD
    RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_QUIET OUTPUT_STRIP_TRAILING_WHITESPACE)
  if(rc EQUAL 0)
    string(REPLACE "\n" ";" lines "${out}")
    list(LENGTH lines n)
    if(n EQUAL 2)
      list(GET lines 0 top)
      list(GET lines 1 head)
      file(REAL_PATH "${top}" top)
      file(REAL_PATH "${SOURCE_DIR}" src)
      # A tarball unpacked inside some other checkout is not that checkout.
      if(top STREQUAL src AND head MATCHES "^[0-9a-f]+$")
        set(AMFLOW_COMMIT "${head}")
        # --no-optional-locks: no index refresh, so that a build never
        # fights a git command running beside it.
        execute_process(
          COMMAND "${GIT_EXECUTABLE}" --no-optional-locks -C "${SOURCE_DIR}"
                  status --porcelain --untracked-files=no
          RESULT_VARIABLE rc OUTPUT_VARIABLE status ERROR_QUIET)
        if(rc EQUAL 0)
          if(status STREQUAL "")
            set(AMFLOW_DIRTY "false")
          else()
            set(AMFLOW_DIRTY "true")
          endif()
        endif()
      endif()
    endif()
  endif()
endif()

configure_file("${TEMPLATE}" "${OUTPUT}" @ONLY)
