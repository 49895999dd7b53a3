#pragma once
/// @file
/// Commands a plugin contributes to the `amflow` CLI (`amflow <name> ...`).
///
/// ```cpp
/// #include <amflow/command.hpp>
/// int train_main(int argc, char** argv);  // argv[0] is "amflow train"
/// AMFLOW_PLUGIN(my_plugin, "1.0.0", ...)
/// AMFLOW_PLUGIN_COMMANDS(amflow::command("train", "Train a policy from demonstrations",
///                                        &train_main))
/// ```
/// The macro defines the C-linkage data symbol `amflow_plugin_commands`, next
/// to the plugin's manifest (a plugin with commands is still a plugin: it
/// needs AMFLOW_PLUGIN, whose checks of ABI, compiler and standard library
/// apply to its commands too). `amflow` reads the table without calling
/// anything in the plugin; it calls `main` only when the user runs that
/// command, with the arguments after the command's name. A command's `main`
/// behaves like a program's: it parses its own arguments, prints its own
/// help and errors, and returns the exit status (the CLI's convention:
/// 0 success, 1 the work failed, 2 invalid input). It should not let an
/// exception escape; `amflow` reports one that does and exits with 1.
///
/// Built-in commands (run, check, ...) take precedence over contributed ones
/// of the same name; between plugins, the first in the plugin search path wins.

#include <cstdint>

#include "amflow/plugin.hpp"

namespace amflow {

/// One contributed command. Plain C layout.
struct CommandInfo {
  const char* name;  ///< what follows `amflow`: lower case letters, digits, '-', '_'
  const char* help;  ///< one line, shown by `amflow --help`
  /// The command; argv[0] is "amflow <name>", argv[argc] is null.
  int (*main)(int argc, char** argv);
};

inline constexpr std::uint32_t kCommandTableMagic = 0x414d4643u;  // "AMFC"
/// Layout version of CommandTable/CommandInfo (independent of the node ABI:
/// the table only holds C types).
inline constexpr std::uint32_t kCommandTableVersion = 1u;

/// The table `amflow_plugin_commands`. Plain C layout; `magic` and `version`
/// never move.
struct CommandTable {
  std::uint32_t magic;
  std::uint32_t version;
  std::uint32_t num_commands;
  const CommandInfo* commands;
};

/// The CommandInfo of a command.
constexpr CommandInfo command(const char* name, const char* help,
                              int (*main)(int argc, char** argv)) {
  return CommandInfo{name, help, main};
}

}  // namespace amflow

/// Exports the plugin's commands. Use at most once per plugin, at namespace
/// scope, in addition to AMFLOW_PLUGIN.
/// @param ... one amflow::command("name", "help", &function) per command
#define AMFLOW_PLUGIN_COMMANDS(...)                                                \
  namespace {                                                                      \
  constexpr ::amflow::CommandInfo amflow_plugin_command_infos_[] = {__VA_ARGS__};  \
  }                                                                                \
  extern "C" AMFLOW_EXPORT const ::amflow::CommandTable amflow_plugin_commands;    \
  extern "C" AMFLOW_EXPORT const ::amflow::CommandTable amflow_plugin_commands = { \
      ::amflow::kCommandTableMagic, ::amflow::kCommandTableVersion,                \
      static_cast<std::uint32_t>(sizeof(amflow_plugin_command_infos_) /            \
                                 sizeof(amflow_plugin_command_infos_[0])),         \
      amflow_plugin_command_infos_}
