# Instrumentation of the fuzz build (AMFLOW_FUZZ): every amflow object gets
# libFuzzer's coverage hooks and AddressSanitizer + UndefinedBehaviorSanitizer;
# only the fuzz targets themselves link libFuzzer's main (-fsanitize=fuzzer,
# in fuzz/CMakeLists.txt). UB aborts (no recovery), so that libFuzzer sees it
# as a crash and saves the input. Debian's libraries (yaml-cpp, HDF5,
# libtorch, nlohmann_json is header-only and so is instrumented) are not.
set(AMFLOW_SANITIZERS "address,undefined")
add_compile_options(-fsanitize=fuzzer-no-link,${AMFLOW_SANITIZERS}
  -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
add_link_options(-fsanitize=${AMFLOW_SANITIZERS})
