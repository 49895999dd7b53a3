// The `amflow` command: a dispatcher. Each built-in command has its file
// (cmd_*.cpp: run, check, graph, compare, compare-task, report, collect,
// export, plugins); a first argument that is none of them names a command a
// plugin contributes (contributed.cpp; sdk: amflow/command.hpp).
#include <CLI/CLI.hpp>
#include <cstdio>

#include "amflow/framework/plugin_registry.hpp"
#include "amflow/framework/provenance.hpp"
#include "amflow/version.hpp"
#include "cli.hpp"

using namespace amflow;
using namespace amflow::cli;

int main(int argc, char** argv) {
  CLI::App app{"amflow " AMFLOW_SDK_VERSION
               ": dataflow engine for aerial manipulation.\n"
               "Exit status: 0 success, 1 the run failed (a node faulted), 2 invalid input."};
  app.require_subcommand(1);
  app.footer([&app] { return contributed_help(app); });
  const BuildInfo& build = build_info();
  app.set_version_flag("--version",
                       version_line(build) + "\n  SDK " AMFLOW_SDK_VERSION ", ABI " +
                           std::to_string(AMFLOW_SDK_ABI_VERSION) + "; " + build.compiler + ", " +
                           (build.build_type.empty() ? "no build type" : build.build_type));

  const std::vector<Command> commands = {add_run(app),     add_check(app),        add_graph(app),
                                         add_compare(app), add_compare_task(app), add_report(app),
                                         add_collect(app), add_export(app),       add_plugins(app)};

  // A first argument that is no option and no built-in names a plugin's command.
  if (argc >= 2 && argv[1][0] != '-' && !is_builtin(app, argv[1])) {
    try {
      return run_contributed(app, argc, argv);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "error: %s\n", e.what());
      return kExitInvalid;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : kExitInvalid;
  }
  try {
    for (const Command& c : commands)
      if (c.app->parsed()) return c.run();
  } catch (const ConfigurationError& e) {
    return report_config_error(e);
  } catch (const PluginError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return kExitInvalid;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return kExitRunFailed;
  }
  return kExitInvalid;
}
