# load: a pipeline file and its layers become one located tree and a PipelineConfig.
add_library(amflow_load STATIC
  src/diagnostics.cpp
  src/yaml_tree.cpp
  src/pipeline.cpp
  src/pipeline_layers.cpp
  src/pipeline_schema.cpp
  src/pipeline_faults.cpp)
target_include_directories(amflow_load PUBLIC include)
target_link_libraries(amflow_load PUBLIC amflow::sdk yaml-cpp)
