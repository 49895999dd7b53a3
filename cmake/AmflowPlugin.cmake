# amflow_add_plugin(<name> SOURCES <src>... [LINK <target>...])
#
# Builds plugin <name> as a MODULE library named amflow_<name>.so with hidden
# visibility (only the manifest is exported), links amflow::sdk, and installs
# it where the engine looks. Used in-tree and by out-of-tree plugin projects
# (find_package(amflow) brings this function).
function(amflow_add_plugin name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LINK" ${ARGN})
  set(target amflow_${name})
  add_library(${target} MODULE ${ARG_SOURCES})
  target_link_libraries(${target} PRIVATE amflow::sdk ${ARG_LINK})
  set_target_properties(${target} PROPERTIES
    PREFIX ""
    OUTPUT_NAME amflow_${name}
    CXX_VISIBILITY_PRESET hidden
    VISIBILITY_INLINES_HIDDEN ON)
  if(DEFINED AMFLOW_PLUGIN_OUTPUT_DIR)
    set_target_properties(${target} PROPERTIES LIBRARY_OUTPUT_DIRECTORY "${AMFLOW_PLUGIN_OUTPUT_DIR}")
    # In-tree: the plugin index (amflow_plugin_index) is written after it.
    set_property(GLOBAL APPEND PROPERTY AMFLOW_PLUGIN_TARGETS ${target})
  endif()
  # In-tree plugins install where the engine looks; out-of-tree ones into
  # their own prefix's lib/amflow/plugins (add it to AMFLOW_PLUGIN_PATH).
  if(DEFINED AMFLOW_PLUGIN_INSTALL_DIR)
    install(TARGETS ${target} LIBRARY DESTINATION ${AMFLOW_PLUGIN_INSTALL_DIR})
  else()
    install(TARGETS ${target} LIBRARY DESTINATION lib/amflow/plugins)
  endif()
endfunction()
