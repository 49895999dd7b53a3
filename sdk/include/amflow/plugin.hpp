#pragma once
/// @file
/// The one export macro of a plugin, and the manifest it defines.
///
/// ```cpp
/// #include <amflow/plugin.hpp>
/// class Gain : public amflow::Node { ... static void describe(amflow::NodeSpec&); };
/// AMFLOW_PLUGIN(my_plugin, "1.0.0", amflow::node_type<Gain>("gain"))
/// ```
/// The macro defines the C-linkage data symbol `amflow_plugin_manifest`. The
/// loader reads it (no code of the plugin runs) and checks the magic number,
/// SDK ABI version, compiler and standard library before it calls anything.

#include <cstdint>

#include "amflow/node.hpp"
#include "amflow/version.hpp"

namespace amflow {

/// One node type of a plugin. Plain C layout.
struct NodeTypeInfo {
  const char* name;                  ///< type name used in pipelines ("wbmpc")
  void (*describe)(NodeSpec& spec);  ///< fills the static description
  Node* (*create)();                 ///< new instance; the engine deletes it
};

inline constexpr std::uint32_t kManifestMagic = 0x414d464cu;  // "AMFL"

/// The manifest every plugin exports. Plain C layout; fields before
/// `node_types` never change meaning across ABI versions.
struct PluginManifest {
  std::uint32_t magic;
  std::uint32_t abi_version;
  const char* sdk_version;
  const char* compiler;
  const char* stdlib;
  const char* plugin_name;
  const char* plugin_version;
  std::uint32_t num_node_types;
  const NodeTypeInfo* node_types;
};

namespace detail {
template <class T>
Node* create_node() {
  return new T();
}
}  // namespace detail

/// The NodeTypeInfo of node class T (which has `static void describe(NodeSpec&)`).
template <class T>
constexpr NodeTypeInfo node_type(const char* type_name) {
  return NodeTypeInfo{type_name, &T::describe, &detail::create_node<T>};
}

}  // namespace amflow

/// Exports the plugin's manifest. Use once per plugin, at namespace scope.
/// @param plugin_name identifier, the plugin's name in pipelines
/// @param plugin_version string literal, semantic version
/// @param ... one amflow::node_type<T>("name") per node type
#define AMFLOW_PLUGIN(plugin_name, plugin_version, ...)                              \
  namespace {                                                                        \
  constexpr ::amflow::NodeTypeInfo amflow_plugin_node_types_[] = {__VA_ARGS__};      \
  }                                                                                  \
  extern "C" AMFLOW_EXPORT const ::amflow::PluginManifest amflow_plugin_manifest;    \
  extern "C" AMFLOW_EXPORT const ::amflow::PluginManifest amflow_plugin_manifest = { \
      ::amflow::kManifestMagic,                                                      \
      AMFLOW_SDK_ABI_VERSION,                                                        \
      AMFLOW_SDK_VERSION,                                                            \
      AMFLOW_COMPILER_ID,                                                            \
      AMFLOW_STDLIB_ID,                                                              \
      #plugin_name,                                                                  \
      plugin_version,                                                                \
      static_cast<std::uint32_t>(sizeof(amflow_plugin_node_types_) /                 \
                                 sizeof(amflow_plugin_node_types_[0])),              \
      amflow_plugin_node_types_}
