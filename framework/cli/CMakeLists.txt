# cli: the `amflow` command; main.cpp dispatches, each command has its file.
add_executable(amflow main.cpp common.cpp contributed.cpp cmd_run.cpp cmd_check.cpp
  cmd_compare.cpp cmd_report.cpp cmd_collect.cpp cmd_export.cpp cmd_plugins.cpp)
target_link_libraries(amflow PRIVATE amflow_framework CLI11::CLI11 nlohmann_json::nlohmann_json)
add_dependencies(amflow amflow_video_writer)
install(TARGETS amflow RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
