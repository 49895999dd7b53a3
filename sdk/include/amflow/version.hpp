#pragma once
/// @file
/// SDK version and the binary-interface identity a plugin is built against.

#include <cstdint>

/// Bumped whenever a change to the SDK headers changes the layout or meaning
/// of anything that crosses the plugin boundary (Node, ports, messages,
/// manifest). The loader refuses a plugin whose ABI version differs. The
/// test `sdk_abi_record` fails when a header under sdk/include/amflow/
/// changes (comments and whitespace aside) without this number changing:
/// bump it, then run scripts/update_sdk_abi.sh to update sdk/abi.txt.
#define AMFLOW_SDK_ABI_VERSION 4u

/// Human-readable SDK version (semantic versioning).
#define AMFLOW_SDK_VERSION "0.1.0"

#define AMFLOW_STRINGIFY_IMPL(x) #x
#define AMFLOW_STRINGIFY(x) AMFLOW_STRINGIFY_IMPL(x)

#if defined(__clang__)
#define AMFLOW_COMPILER_ID "clang " AMFLOW_STRINGIFY(__clang_major__)
#elif defined(__GNUC__)
#define AMFLOW_COMPILER_ID "gcc " AMFLOW_STRINGIFY(__GNUC__)
#else
#define AMFLOW_COMPILER_ID "unknown"
#endif

// The standard-library identity: which library, its release, and the
// std::string/std::list ABI flag. Two sides must agree exactly, because
// std::string, std::vector and std::shared_ptr cross the boundary.
#if defined(_GLIBCXX_RELEASE)
#define AMFLOW_STDLIB_ID                                                         \
  "libstdc++ " AMFLOW_STRINGIFY(_GLIBCXX_RELEASE) " cxx11abi=" AMFLOW_STRINGIFY( \
      _GLIBCXX_USE_CXX11_ABI)
#elif defined(_LIBCPP_VERSION)
#define AMFLOW_STDLIB_ID "libc++ " AMFLOW_STRINGIFY(_LIBCPP_VERSION)
#else
#define AMFLOW_STDLIB_ID "unknown"
#endif
