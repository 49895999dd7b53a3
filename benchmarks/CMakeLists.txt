# Google Benchmark programs (never timed unit tests). Results and the exact
# commands: docs/benchmarks.md.
add_executable(bench_engine bench_engine.cpp)
target_link_libraries(bench_engine PRIVATE amflow_framework benchmark::benchmark)
target_compile_definitions(bench_engine PRIVATE AMFLOW_BUILD_PLUGIN_DIR="${AMFLOW_PLUGIN_OUTPUT_DIR}")
add_dependencies(bench_engine amflow_basic)

add_executable(bench_recorder bench_recorder.cpp)
target_link_libraries(bench_recorder PRIVATE amflow_framework benchmark::benchmark)
