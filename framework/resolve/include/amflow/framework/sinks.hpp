#pragma once
/// @file
/// Sinks contributed by plugins (sdk: amflow/sink.hpp): found in the plugins
/// of the search path, offered as `amflow run --NAME`.

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "amflow/framework/plugin_registry.hpp"
#include "amflow/sink.hpp"

namespace amflow {

/// One sink type of a loaded plugin.
struct PluginSink {
  std::string name;
  SinkSpec spec;
  const SinkTypeInfo* info = nullptr;
  std::shared_ptr<LoadedPlugin> plugin;  ///< keeps the library loaded
  /// A new sink (the plugin stays loaded as long as the sink lives).
  std::shared_ptr<Sink> create() const;
};

/// The sinks of a loaded plugin, in the order it declares them (none if it
/// exports no `amflow_plugin_sinks`). Calls only the sinks' describe().
/// @throws PluginError for a table with a bad magic number or version, an
/// incomplete entry, a malformed name, or a name declared twice.
std::vector<PluginSink> plugin_sinks(const std::shared_ptr<LoadedPlugin>& plugin);

/// The sinks of the plugins in some folders, and the errors of the plugins
/// or tables that were rejected. A name offered by several plugins appears
/// once: the first plugin's.
struct SinkCatalog {
  std::vector<PluginSink> sinks;
  std::vector<std::string> errors;
  const PluginSink* find(const std::string& name) const;
};

/// Loads every amflow_*.so in `search_dirs` (as find_commands does) and reads
/// its sinks.
SinkCatalog find_sinks(const std::vector<std::filesystem::path>& search_dirs);

}  // namespace amflow
