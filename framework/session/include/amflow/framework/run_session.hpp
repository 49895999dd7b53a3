#pragma once
/// @file
/// One run as a library call: RunSession owns everything a run is, from the
/// pipeline file and its layers to the exit status (resolution, the run
/// folder, provenance, the engine and its executor, the sinks, the summary).
/// `amflow run`, `compare-task`, `collect` and `report --video` go through
/// it, and so does the Python binding.
///
/// ```cpp
/// amflow::RunRequest req;
/// req.pipeline = "pipelines/examples/pid_mass.yaml";
/// req.load.seed = 3;
/// amflow::RunSession session(req);          // loads and resolves (or throws)
/// const amflow::RunOutcome& r = session.run();
/// double e = r.result.metrics.at("rms_error");
/// std::puts(amflow::summary_text(session, r).c_str());
/// ```

#include <csignal>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "amflow/framework/engine.hpp"
#include "amflow/framework/graph.hpp"
#include "amflow/framework/sink_host.hpp"

namespace amflow {

/// A sink the run should feed: a built-in one ("video") or a plugin's
/// ("bag"), with its options (name -> value as text).
struct SinkRequest {
  std::string name;
  std::map<std::string, std::string> options;
};

/// What a run is asked to be.
struct RunRequest {
  std::filesystem::path pipeline;  ///< the pipeline file
  LoadOptions load;                ///< --set overrides, variant, seed
  /// The run folder: exactly `run_dir` if set, otherwise a new
  /// `out_root/NAME/TIME-seedN[-VARIANT]`.
  std::filesystem::path out_root = "runs";
  std::filesystem::path run_dir;
  /// False: no run folder at all (and so no run.db; `amflow collect`'s runs,
  /// whose recording node writes what matters). Sinks need a folder.
  bool write_folder = true;
  /// True: run.db is committed while the run goes (a crash keeps it up to
  /// the last commit); false: written once at the end (`--record-at-end`).
  bool record_while_running = true;
  std::vector<SinkRequest> sinks;
  /// Where the nodes' log lines of at least this level also go to stderr
  /// (every line goes to log.txt).
  LogLevel terminal_level = LogLevel::kWarn;
  /// Polled between ticks; true ends the run as interrupted.
  std::function<bool()> interrupted;
  /// Called about every 0.5% of the run with the time reached.
  std::function<void(Time now, Time end)> progress;
  /// Plugin folders; empty: the default search path of the pipeline's folder.
  std::vector<std::filesystem::path> plugin_dirs;
};

/// A request the session refuses before anything runs: an invalid option
/// (exit status 2) or a sink that cannot write (exit status 1).
class RunRefused : public std::runtime_error {
 public:
  RunRefused(int exit_status, const std::string& what)
      : std::runtime_error(what), exit_status_(exit_status) {}
  int exit_status() const { return exit_status_; }

 private:
  int exit_status_;
};

/// How a run ended.
struct RunOutcome {
  RunResult result;
  std::vector<SinkOutcome> sinks;  ///< each sink's report, in order
  std::filesystem::path folder;    ///< the run folder (empty without one)
  std::string db_line;             ///< run.db's counters, for the log ("" without)
  /// A sink that failed to finish (its error is in `sinks`).
  bool sink_failed() const;
  /// The CLI's convention: 0 completed (and every sink finished), 1 the run
  /// or a sink failed, 128 + `signal` interrupted.
  int exit_status(int signal = SIGINT) const;
};

class RunSession {
 public:
  /// Reads the pipeline with its layers, loads its plugins and resolves the
  /// graph. @throws ConfigurationError with every error found (file, line,
  /// key, what is valid); nothing is written then.
  explicit RunSession(RunRequest request);
  ~RunSession();
  RunSession(const RunSession&) = delete;
  RunSession& operator=(const RunSession&) = delete;

  const RunRequest& request() const { return req_; }
  const PipelineConfig& config() const;
  const ResolvedGraph& graph() const;
  const PluginRegistry& plugins() const;
  /// What resolution dropped on purpose (a type change's inherited keys).
  const std::vector<Diagnostic>& notes() const;

  /// Runs it, once: makes the run folder, writes pipeline.yaml and
  /// provenance.json, opens the sinks, builds the engine (every node
  /// configured), executes, writes metrics.json and run.db, finishes the
  /// sinks. @throws RunRefused for invalid sink options or a sink that cannot
  /// write (nothing ran), ConfigurationError when a node refuses its
  /// configuration (provenance and log are written then), std::logic_error
  /// if called twice.
  const RunOutcome& run();

 private:
  struct Impl;
  RunRequest req_;
  std::unique_ptr<Impl> impl_;
};

/// The run's summary as `amflow run` prints it: status, the nodes' table,
/// message ages (realtime), the metrics, the sinks' lines and the folder.
std::string summary_text(const RunSession& session, const RunOutcome& outcome);

/// "12.3 us", "4.56 ms", "7.89 s".
std::string human_seconds(double s);

}  // namespace amflow
