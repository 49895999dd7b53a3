// A plugin that claims another standard library: C++ objects cannot cross.
#include "amflow/plugin.hpp"

namespace {
void describe_fails(amflow::NodeSpec&) {
  throw std::runtime_error("describe() must not be called");
}
amflow::Node* create_fails() { throw std::runtime_error("create() must not be called"); }
constexpr amflow::NodeTypeInfo kTypes[] = {{"other_node", &describe_fails, &create_fails}};
}  // namespace

extern "C" AMFLOW_EXPORT const amflow::PluginManifest amflow_plugin_manifest;
extern "C" AMFLOW_EXPORT const amflow::PluginManifest amflow_plugin_manifest = {
    amflow::kManifestMagic,
    AMFLOW_SDK_ABI_VERSION,
    AMFLOW_SDK_VERSION,
    "clang 3",
    "libc++ 1000",
    "broken_wrong_compiler",
    "1.0.0",
    1,
    kTypes};
