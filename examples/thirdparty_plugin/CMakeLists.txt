# An out-of-tree amflow plugin: all it needs is an installed amflow.
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=/path/to/amflow/prefix
#   cmake --build build
#   AMFLOW_PLUGIN_PATH=$PWD/build amflow run pipeline.yaml
cmake_minimum_required(VERSION 3.20)
project(amflow_example_plugin LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(amflow 0.1 REQUIRED)

# Builds amflow_moving_average.so (a MODULE library, hidden visibility,
# linked to amflow::sdk) and installs it under lib/amflow/plugins.
amflow_add_plugin(moving_average SOURCES src/moving_average.cpp)
