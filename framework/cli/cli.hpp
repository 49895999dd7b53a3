#pragma once
// What the `amflow` command's files share: exit codes, the common pipeline
// options, validators, signals, diagnostics on the terminal, the plots.
#include <CLI/CLI.hpp>
#include <atomic>
#include <csignal>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "amflow/framework/diagnostics.hpp"
#include "amflow/framework/pipeline.hpp"

namespace amflow::cli {

inline constexpr int kExitOk = 0;
inline constexpr int kExitRunFailed = 1;
inline constexpr int kExitInvalid = 2;

/// A subcommand and what runs it once the command line is parsed.
struct Command {
  CLI::App* app = nullptr;
  std::function<int()> run;
};

// One function per command (cmd_*.cpp) adds its subcommand to `app`.
Command add_run(CLI::App& app);
Command add_check(CLI::App& app);
Command add_graph(CLI::App& app);
Command add_compare(CLI::App& app);
Command add_compare_task(CLI::App& app);
Command add_report(CLI::App& app);
Command add_collect(CLI::App& app);
Command add_export(CLI::App& app);
Command add_plugins(CLI::App& app);

/// `amflow NAME ...` for a command a plugin contributes (contributed.cpp).
bool is_builtin(const CLI::App& app, const std::string& name);
std::string contributed_help(const CLI::App& app);
int run_contributed(const CLI::App& app, int argc, char** argv);

/// Set by SIGINT, SIGTERM or SIGHUP (catch_stop_signals): the run stops at
/// the next tick; a second signal ends the process at once.
extern std::atomic<bool> g_interrupted;
extern volatile std::sig_atomic_t g_signal;
void catch_stop_signals();
/// 128 + the signal that stopped the run (SIGINT if none was caught).
int stop_signal();

/// The pipeline file and its layers: --set, --variant, --seed.
struct Common {
  std::string pipeline;
  std::vector<std::string> sets;
  std::string variant;
  std::optional<std::uint64_t> seed;
  void add(CLI::App* app);
  LoadOptions options() const;
};

extern const CLI::Validator kSeedValidator;
extern const CLI::Validator kCountValidator;

/// A diagnostic as a compiler prints it: location, message, the source line
/// with a caret under the column.
void print_diagnostic(const Diagnostic& d);
/// Prints every diagnostic; returns kExitInvalid.
int report_config_error(const ConfigurationError& e);
std::string note_text(const Diagnostic& n);

/// <exe>/../share/amflow (report.py and friends).
std::filesystem::path data_dir();
/// plots/*.png of a run or comparison folder, by report.py.
int draw_plots(const std::filesystem::path& dir);

/// Sinks of plugins on the command line: `--NAME` turns sink NAME on,
/// `--NAME-OPTION VALUE` (or `=VALUE`) sets an option. Reads `extras`
/// (what CLI11 did not know) against the sinks on the plugin search path.
/// @throws CLI::ParseError-like std::invalid_argument naming the option
/// and the valid ones.
struct SinkArgs {
  std::vector<std::pair<std::string, std::map<std::string, std::string>>> sinks;
  std::vector<std::string> tokens;  ///< as given, for the runs of a comparison
};
SinkArgs parse_sink_args(const std::vector<std::string>& extras);
/// "Sinks from plugins: ..." for a subcommand's --help.
std::string sink_help();

/// The videos of these seeds of a comparison folder, every variant (cmd_report.cpp).
int compare_videos(const std::filesystem::path& folder, const std::vector<std::uint64_t>& seeds);

}  // namespace amflow::cli
