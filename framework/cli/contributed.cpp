// Commands that plugins contribute (sdk: amflow/command.hpp): `amflow NAME`
// for a NAME that is no built-in, and their lines in `amflow --help`.
#include <cstdio>

#include "amflow/framework/commands.hpp"
#include "cli.hpp"

namespace amflow::cli {

// The commands plugins contribute, from the default search path: from the
// plugin index beside the plugins (no plugin is loaded while it is fresh),
// else by loading them. Plugins that fail to load contribute nothing;
// `amflow plugins` reports them.
namespace {

CommandCatalog contributed_commands() {
  return find_commands(PluginRegistry::default_search_path({}));
}

}  // namespace

bool is_builtin(const CLI::App& app, const std::string& name) {
  for (const auto* sub : app.get_subcommands({}))
    if (sub->get_name() == name) return true;
  return false;
}

// For `amflow --help`: the contributed commands, with their plugin.
std::string contributed_help(const CLI::App& app) {
  const auto catalog = contributed_commands();
  std::vector<const PluginCommand*> shown;
  std::size_t width = 0;
  for (const auto& cmd : catalog.commands)
    if (!is_builtin(app, cmd.name)) {
      shown.push_back(&cmd);
      width = std::max(width, cmd.name.size());
    }
  if (shown.empty()) return "Commands from plugins: none found (see `amflow plugins`)";
  std::string s = "Commands from plugins (amflow NAME --help for their options):";
  for (const auto* cmd : shown)
    s += "\n  " + cmd->name + std::string(width - cmd->name.size() + 2, ' ') + cmd->help +
         " [plugin " + cmd->plugin + "]";
  return s;
}

// `amflow NAME ...` where NAME is no built-in: a plugin's command, or an
// error naming NAME with the commands there are.
int run_contributed(const CLI::App& app, int argc, char** argv) {
  const std::string name = argv[1];
  const auto catalog = contributed_commands();
  if (const auto* cmd = catalog.find(name)) {
    std::fflush(stdout);
    return run_command(*cmd, std::vector<std::string>(argv + 2, argv + argc));
  }
  std::vector<std::string> names, shown;  // "echo", "echo (some_plugin)"
  for (const auto* sub : app.get_subcommands({})) {
    names.push_back(sub->get_name());
    shown.push_back(sub->get_name());
  }
  for (const auto& cmd : catalog.commands)
    if (!is_builtin(app, cmd.name)) {
      names.push_back(cmd.name);
      shown.push_back(cmd.name + " (" + cmd.plugin + ")");
    }
  std::fprintf(stderr, "error: unknown command '%s'%s\n  commands: %s\n  (amflow --help)\n",
               name.c_str(), did_you_mean(name, names).c_str(), join(shown).c_str());
  return kExitInvalid;
}

}  // namespace amflow::cli
