# record: the run folder (pipeline.yaml, provenance, log, run.db, metrics) and
# the built-in sinks.
add_library(amflow_record STATIC
  src/recorder.cpp
  src/run_dir.cpp
  src/run_db.cpp
  src/provenance.cpp
  src/tum_export.cpp
  src/video.cpp
  src/sink_host.cpp
  src/builtin_sinks.cpp
  ${AMFLOW_BUILD_INFO_CPP})
add_dependencies(amflow_record amflow_build_info)
target_include_directories(amflow_record PUBLIC include)
target_link_libraries(amflow_record
  PUBLIC amflow_engine
    nlohmann_json::nlohmann_json  # provenance.hpp returns nlohmann::ordered_json
  PRIVATE SQLite::SQLite3 OpenSSL::Crypto)
