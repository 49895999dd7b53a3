// A plugin built against a future SDK: ABI version 999. The loader must
// refuse it by reading the manifest only, without calling describe().
#include "amflow/plugin.hpp"

namespace {
void describe_fails(amflow::NodeSpec&) {
  throw std::runtime_error("describe() must not be called");
}
amflow::Node* create_fails() { throw std::runtime_error("create() must not be called"); }
constexpr amflow::NodeTypeInfo kTypes[] = {{"future_node", &describe_fails, &create_fails}};
}  // namespace

extern "C" AMFLOW_EXPORT const amflow::PluginManifest amflow_plugin_manifest;
extern "C" AMFLOW_EXPORT const amflow::PluginManifest amflow_plugin_manifest = {
    amflow::kManifestMagic,
    999u,
    "9.0.0",
    AMFLOW_COMPILER_ID,
    AMFLOW_STDLIB_ID,
    "broken_wrong_abi",
    "9.0.0",
    1,
    kTypes};
