#include "amflow/framework/commands.hpp"

#include <algorithm>
#include <boost/dll/shared_library.hpp>
#include <cstdio>
#include <exception>
#include <set>

#include "amflow/framework/plugin_index.hpp"

namespace fs = std::filesystem;

namespace amflow {

namespace {

constexpr const char* kCommandsSymbol = "amflow_plugin_commands";

bool valid_name(const std::string& n) {
  if (n.empty() || n.front() == '-') return false;
  for (char c : n)
    if (!((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '-' || c == '_')) return false;
  return true;
}

/// The command table of a loaded plugin, checked; null if it has none.
/// @throws PluginError (see plugin_commands).
const CommandTable* command_table(const LoadedPlugin& plugin) {
  const auto lib = std::static_pointer_cast<boost::dll::shared_library>(plugin.library);
  if (!lib || !lib->has(kCommandsSymbol)) return nullptr;
  const auto& t = lib->get<const CommandTable>(kCommandsSymbol);
  const std::string where = "plugin '" + plugin.path.string() + "'";
  if (t.magic != kCommandTableMagic)
    throw PluginError(where + ": corrupt command table (bad magic number)");
  if (t.version != kCommandTableVersion)
    throw PluginError(where + " has a command table of version " + std::to_string(t.version) +
                      ", but this amflow reads version " + std::to_string(kCommandTableVersion) +
                      ": rebuild the plugin against this SDK");
  std::set<std::string> seen;
  for (std::uint32_t i = 0; i < t.num_commands; ++i) {
    const CommandInfo& c = t.commands[i];
    if (!c.name || !c.main)
      throw PluginError(where + ": command #" + std::to_string(i) + " is incomplete");
    const std::string name = c.name;
    if (!valid_name(name))
      throw PluginError(where + ": command name '" + name +
                        "' is not lower case letters, digits, '-' and '_'");
    if (!seen.insert(name).second)
      throw PluginError(where + " declares command '" + name + "' twice");
  }
  return &t;
}

}  // namespace

std::vector<PluginCommand> plugin_commands(const std::shared_ptr<LoadedPlugin>& plugin) {
  std::vector<PluginCommand> out;
  const CommandTable* t = command_table(*plugin);
  if (!t) return out;
  for (std::uint32_t i = 0; i < t->num_commands; ++i) {
    const CommandInfo& c = t->commands[i];
    out.push_back({c.name, c.help ? c.help : "", plugin->name, plugin->path});
  }
  return out;
}

const PluginCommand* CommandCatalog::find(const std::string& name) const {
  for (const auto& c : commands)
    if (c.name == name) return &c;
  return nullptr;
}

CommandCatalog find_commands(const std::vector<fs::path>& search_dirs) {
  CommandCatalog cat;
  const PluginIndex index = PluginIndex::read(search_dirs);
  for (const PluginIndexEntry& p : index.plugins()) {
    if (!p.error.empty() || !p.commands_error.empty()) {
      cat.errors.push_back(p.error.empty() ? p.commands_error : p.error);
      continue;
    }
    for (const auto& c : p.commands)
      if (!cat.find(c.name)) cat.commands.push_back({c.name, c.help, p.name, p.path});
  }
  return cat;
}

int run_command(const PluginCommand& command, const std::vector<std::string>& args) {
  // The registry keeps the plugin loaded while its command runs.
  PluginRegistry reg({});
  const auto plugin = reg.load(command.file.string());
  const CommandTable* t = command_table(*plugin);
  const CommandInfo* info = nullptr;
  for (std::uint32_t i = 0; t && i < t->num_commands && !info; ++i)
    if (command.name == t->commands[i].name) info = &t->commands[i];
  if (!info)
    throw PluginError("plugin '" + plugin->path.string() + "' no longer has command '" +
                      command.name + "'");
  std::vector<std::string> storage;
  storage.reserve(args.size() + 1);
  storage.push_back("amflow " + command.name);
  storage.insert(storage.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& s : storage) argv.push_back(s.data());
  argv.push_back(nullptr);
  try {
    return info->main(static_cast<int>(storage.size()), argv.data());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: command '%s' of plugin '%s' failed: %s\n", command.name.c_str(),
                 command.plugin.c_str(), e.what());
  } catch (...) {
    std::fprintf(stderr, "error: command '%s' of plugin '%s' threw a non-standard exception\n",
                 command.name.c_str(), command.plugin.c_str());
  }
  return 1;
}

}  // namespace amflow
