#include "amflow/framework/sinks.hpp"

#include <algorithm>
#include <boost/dll/shared_library.hpp>
#include <set>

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

}  // namespace

std::shared_ptr<Sink> PluginSink::create() const {
  Sink* raw = info->create();
  // The deleter holds the plugin: its code must outlive the object.
  return std::shared_ptr<Sink>(raw, [keep = plugin](Sink* s) { delete s; });
}

std::vector<PluginSink> plugin_sinks(const std::shared_ptr<LoadedPlugin>& plugin) {
  std::vector<PluginSink> out;
  const auto lib = std::static_pointer_cast<boost::dll::shared_library>(plugin->library);
  if (!lib || !lib->has(kSinksSymbol)) return out;
  const auto& t = lib->get<const SinkTable>(kSinksSymbol);
  const std::string where = "plugin '" + plugin->path.string() + "'";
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
    PluginSink ps{name, {}, &s, plugin};
    s.describe(ps.spec);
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
  for (const auto& f : PluginRegistry::plugin_files(search_dirs)) {
    try {
      PluginRegistry reg({});
      for (auto& s : plugin_sinks(reg.load(f.string())))
        if (!cat.find(s.name)) cat.sinks.push_back(std::move(s));
    } catch (const PluginError& e) {
      cat.errors.push_back(e.what());
    }
  }
  return cat;
}

}  // namespace amflow
