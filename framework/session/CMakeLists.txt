# session: RunSession, one run as a library call (what `amflow run`,
# `compare-task`, `collect`, `report --video` and the Python binding use).
add_library(amflow_session STATIC src/run_session.cpp src/summary.cpp)
target_include_directories(amflow_session PUBLIC include)
target_link_libraries(amflow_session PUBLIC amflow_record)
