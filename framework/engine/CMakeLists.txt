# engine: a resolved graph instantiated, wired and executed.
add_library(amflow_engine STATIC
  src/engine.cpp
  src/node_runtime.cpp
  src/node_context.cpp
  src/stepping.cpp
  src/sim_executor.cpp
  src/realtime_executor.cpp
  src/fault_injection.cpp
  src/run_record.cpp
  src/ports_impl.cpp)
target_include_directories(amflow_engine PUBLIC include)
target_link_libraries(amflow_engine PUBLIC amflow_resolve Threads::Threads)
