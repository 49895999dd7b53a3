# compare: variants on paired seeds, run locally or on Slurm, and their statistics.
add_library(amflow_compare STATIC
  src/stats.cpp
  src/compare.cpp
  src/compare_exec.cpp
  src/compare_slurm.cpp
  src/compare_report.cpp)
target_include_directories(amflow_compare PUBLIC include)
target_link_libraries(amflow_compare PUBLIC amflow_session PRIVATE nlohmann_json::nlohmann_json)
