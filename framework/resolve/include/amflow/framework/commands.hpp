#pragma once
/// @file
/// Commands contributed by plugins (sdk: amflow/command.hpp): found in the
/// loaded plugins of a registry, run by `amflow <name>`.

#include <memory>
#include <string>
#include <vector>

#include "amflow/command.hpp"
#include "amflow/framework/plugin_registry.hpp"

namespace amflow {

/// One command a plugin contributes. Found without loading the plugin when
/// the plugin index has it (plugin_index.hpp); run_command() loads it.
struct PluginCommand {
  std::string name;
  std::string help;
  std::string plugin;          ///< the plugin's name
  std::filesystem::path file;  ///< the plugin's file
};

/// The commands of a loaded plugin, in the order it declares them (none if it
/// exports no `amflow_plugin_commands`). Reads the table only; calls nothing.
/// @throws PluginError for a table with a bad magic number or version, an
/// incomplete entry, a malformed name, or a name declared twice.
std::vector<PluginCommand> plugin_commands(const std::shared_ptr<LoadedPlugin>& plugin);

/// The commands of the plugins in some folders, and the errors of the plugins
/// or tables that were rejected. A name offered by several plugins appears
/// once: the first plugin's.
struct CommandCatalog {
  std::vector<PluginCommand> commands;
  std::vector<std::string> errors;
  const PluginCommand* find(const std::string& name) const;
};

/// The commands of every amflow_*.so in `search_dirs` (in order, files
/// sorted; the first of a file name wins, as for node types), from the
/// folders' plugin index where it is fresh; a plugin it does not describe
/// is loaded, into a registry of its own (so that two plugins that offer
/// the same node type still both contribute their commands).
CommandCatalog find_commands(const std::vector<std::filesystem::path>& search_dirs);

/// Runs a command: loads its plugin, then calls it with `args`, the
/// arguments after its name. Returns its exit status; an exception that
/// escapes it is reported on stderr and gives 1. @throws PluginError if the
/// plugin cannot be loaded or no longer has the command.
int run_command(const PluginCommand& command, const std::vector<std::string>& args);

}  // namespace amflow
