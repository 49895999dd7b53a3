# Task metrics shared by the simulator and the evaluation nodes (Eigen only):
# insertion success and the paper's rho_ee and U_tilt.
add_library(amflow_common_task STATIC src/metrics.cpp)
add_library(amflow::common_task ALIAS amflow_common_task)
target_include_directories(amflow_common_task PUBLIC include)
target_link_libraries(amflow_common_task PUBLIC amflow::sdk)
set_target_properties(amflow_common_task PROPERTIES POSITION_INDEPENDENT_CODE ON)
