# Installs amflow to a temporary prefix, builds examples/thirdparty_plugin
# against it with find_package(amflow), and runs its pipeline with the
# installed `amflow`; then runs the installed `amflow` on an installed
# pipeline with AMFLOW_PLUGIN_PATH unset, outside the build tree, to check
# that it finds its plugins and scripts in the prefix alone. Fails on any
# step that fails.
set(cwd "${CMAKE_CURRENT_BINARY_DIR}")
function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err
    WORKING_DIRECTORY "${cwd}")
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed (${rc}): ${ARGN}\n${out}\n${err}")
  endif()
  set(LAST_OUTPUT "${out}${err}" PARENT_SCOPE)
endfunction()

file(REMOVE_RECURSE "${WORK_DIR}")
set(prefix "${WORK_DIR}/prefix")
run(${CMAKE_COMMAND} --install "${BUILD_DIR}" --prefix "${prefix}")
run(${CMAKE_COMMAND} -S "${SOURCE_DIR}/examples/thirdparty_plugin" -B "${WORK_DIR}/build"
    -G "${GENERATOR}" -DCMAKE_PREFIX_PATH=${prefix} -DCMAKE_BUILD_TYPE=Release)
run(${CMAKE_COMMAND} --build "${WORK_DIR}/build")
run(${CMAKE_COMMAND} -E env AMFLOW_PLUGIN_PATH=${WORK_DIR}/build
    "${prefix}/bin/amflow" run "${SOURCE_DIR}/examples/thirdparty_plugin/pipeline.yaml" --out "${WORK_DIR}/runs")
message(STATUS "${LAST_OUTPUT}")
if(NOT LAST_OUTPUT MATCHES "smooth_rms_error")
  message(FATAL_ERROR "the example's metric is missing from the run summary")
endif()
file(GLOB_RECURSE metrics "${WORK_DIR}/runs/*/metrics.json")
list(LENGTH metrics n)
if(NOT n EQUAL 1)
  message(FATAL_ERROR "expected one metrics.json, found ${n}")
endif()
file(READ "${metrics}" text)
string(JSON raw GET "${text}" raw_rms_error)
string(JSON smooth GET "${text}" smooth_rms_error)
if(NOT smooth LESS raw)
  message(FATAL_ERROR "moving average did not reduce the error: raw ${raw}, smooth ${smooth}")
endif()
message(STATUS "third-party plugin OK: raw_rms_error ${raw}, smooth_rms_error ${smooth}")

# The installed amflow on its own: plugins from <prefix>/lib/amflow/plugins,
# report.py from <prefix>/share/amflow, nothing from the build tree.
set(cwd "${WORK_DIR}")
set(alone ${CMAKE_COMMAND} -E env --unset=AMFLOW_PLUGIN_PATH)
run(${alone} "${prefix}/bin/amflow" plugins)
if(NOT LAST_OUTPUT MATCHES "${prefix}/lib/amflow/plugins" OR LAST_OUTPUT MATCHES "${BUILD_DIR}/lib/")
  message(FATAL_ERROR "the installed amflow's search path is not the prefix's:\n${LAST_OUTPUT}")
endif()
run(${alone} "${prefix}/bin/amflow" run "${prefix}/share/amflow/pipelines/examples/pid_mass.yaml"
    --plots --set clock.duration=1 --out "${WORK_DIR}/runs-installed")
if(NOT LAST_OUTPUT MATCHES "run 'pid_mass' seed 1 completed")
  message(FATAL_ERROR "the installed pipeline did not complete:\n${LAST_OUTPUT}")
endif()
file(GLOB_RECURSE pngs "${WORK_DIR}/runs-installed/*.png")
if(NOT pngs)
  message(FATAL_ERROR "the installed amflow drew no plots (report.py in ${prefix}/share/amflow?)")
endif()
message(STATUS "installed amflow OK on its own: ${prefix}")

# The installed main job resolves: its plugins, and the files its
# parameters name (the policy's checkpoint, the simulator's models) in the
# prefix, where the installed pipelines look for them.
if(EXISTS "${prefix}/lib/amflow/plugins/amflow_policy_diffusion.so")
  run(${alone} "${prefix}/bin/amflow" check "${prefix}/share/amflow/pipelines/peg_in_hole_outdoor.yaml")
  message(STATUS "installed main job checks: ${LAST_OUTPUT}")
endif()
