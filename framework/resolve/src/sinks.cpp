#include "amflow/framework/sinks.hpp"

#include <algorithm>
#include <boost/dll/shared_library.hpp>
#include <set>

#include "amflow/framework/plugin_index.hpp"

namespace fs = std::filesystem;

namespace amflow {

namespace {

constexpr const char* kSinksSymbol = "amflow_plugin_sinks";

bool valid_name(const std::string& n) {
  if (n.empty() || n.front() == '-') return false;
  for (char c : n)
    if (!((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '-')) return false;
  return true;
}

/// The sink table of a loaded plugin, checked; null if it has none.
/// @throws PluginError (see plugin_sinks).
const SinkTable* sink_table(const LoadedPlugin& plugin) {
  const auto lib = std::static_pointer_cast<boost::dll::shared_library>(plugin.library);
  if (!lib || !lib->has(kSinksSymbol)) return nullptr;
  const auto& t = lib->get<const SinkTable>(kSinksSymbol);
  const std::string where = "plugin '" + plugin.path.string() + "'";
  if (t.magic != kSinkTableMagic)
    throw PluginError(where + ": corrupt sink table (bad magic number)");
  if (t.version != kSinkTableVersion)
    throw PluginError(where + " has a sink table of version " + std::to_string(t.version) +
                      ", but this amflow reads version " + std::to_string(kSinkTableVersion) +
                      ": rebuild the plugin against this SDK");
  std::set<std::string> seen;
  for (std::uint32_t i = 0; i < t.num_sinks; ++i) {
    const SinkTypeInfo& s = t.sinks[i];
    if (!s.name || !s.describe || !s.create)
      throw PluginError(where + ": sink #" + std::to_string(i) + " is incomplete");
    const std::string name = s.name;
    if (!valid_name(name))
      throw PluginError(where + ": sink name '" + name +
                        "' is not lower case letters, digits and '-'");
    if (!seen.insert(name).second) throw PluginError(where + " declares sink '" + name + "' twice");
  }
  return &t;
}

}  // namespace

std::shared_ptr<Sink> PluginSink::create() const {
  PluginRegistry reg({});
  const std::shared_ptr<LoadedPlugin> plugin = reg.load(file.string());
  const SinkTable* t = sink_table(*plugin);
  for (std::uint32_t i = 0; t && i < t->num_sinks; ++i) {
    if (name != t->sinks[i].name) continue;
    Sink* raw = t->sinks[i].create();
    // The deleter holds the plugin: its code must outlive the object.
    return std::shared_ptr<Sink>(raw, [keep = plugin](Sink* s) { delete s; });
  }
  throw PluginError("plugin '" + plugin->path.string() + "' no longer has sink '" + name + "'");
}

std::vector<PluginSink> plugin_sinks(const std::shared_ptr<LoadedPlugin>& plugin) {
  std::vector<PluginSink> out;
  const SinkTable* t = sink_table(*plugin);
  if (!t) return out;
  for (std::uint32_t i = 0; i < t->num_sinks; ++i) {
    PluginSink ps{t->sinks[i].name, {}, plugin->name, plugin->path};
    t->sinks[i].describe(ps.spec);
    out.push_back(std::move(ps));
  }
  return out;
}

const PluginSink* SinkCatalog::find(const std::string& name) const {
  for (const auto& s : sinks)
    if (s.name == name) return &s;
  return nullptr;
}

SinkCatalog find_sinks(const std::vector<fs::path>& search_dirs) {
  SinkCatalog cat;
  const PluginIndex index = PluginIndex::read(search_dirs);
  for (const PluginIndexEntry& p : index.plugins()) {
    if (!p.error.empty() || !p.sinks_error.empty()) {
      cat.errors.push_back(p.error.empty() ? p.sinks_error : p.error);
      continue;
    }
    for (const auto& s : p.sinks)
      if (!cat.find(s.name)) cat.sinks.push_back({s.name, s.spec, p.name, p.path});
  }
  return cat;
}

}  // namespace amflow
