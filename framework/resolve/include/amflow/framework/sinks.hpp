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

/// One sink type a plugin contributes. Found without loading the plugin
/// when the plugin index has it (plugin_index.hpp); create() loads it.
struct PluginSink {
  std::string name;
  SinkSpec spec;
  std::string plugin;          ///< the plugin's name
  std::filesystem::path file;  ///< the plugin's file
  /// A new sink, from the plugin (loaded now if it is not yet; it stays
  /// loaded as long as the sink lives). @throws PluginError if the plugin
  /// cannot be loaded or no longer has the sink.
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

/// The sinks of every amflow_*.so in `search_dirs`, from the plugin index
/// where it is fresh, else by loading the plugin (as find_commands does).
SinkCatalog find_sinks(const std::vector<std::filesystem::path>& search_dirs);

}  // namespace amflow
