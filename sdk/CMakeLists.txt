# The SDK is header-only and depends on Eigen and the C++ standard library:
# a plugin author's build stays small.
add_library(amflow_sdk INTERFACE)
add_library(amflow::sdk ALIAS amflow_sdk)
target_include_directories(amflow_sdk INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(amflow_sdk INTERFACE Eigen3::Eigen)
target_compile_features(amflow_sdk INTERFACE cxx_std_20)
set_target_properties(amflow_sdk PROPERTIES EXPORT_NAME sdk)
