#pragma once
/// @file
/// The engine: instantiates a resolved graph, wires its ports and runs it
/// with the deterministic sim-time executor or the realtime executor.

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "amflow/framework/graph.hpp"

namespace amflow {

class InputPortImpl;

/// How a run ended.
enum class RunStatus { kCompleted, kFaulted, kInterrupted };
const char* to_string(RunStatus s);

/// Per-node statistics of a run.
struct NodeStats {
  std::string name;
  std::string type;
  std::uint64_t steps = 0;
  std::uint64_t faults = 0;
  std::uint64_t overruns = 0;         ///< async activations skipped while busy
  std::uint64_t deadline_misses = 0;  ///< realtime: step ended after its next activation
  double exec_seconds = 0.0;          ///< wall time spent in step (realtime and sim)
  double max_step_seconds = 0.0;
  bool disabled = false;
};

/// Realtime mode: the age of one input's messages at its consumer, in ms
/// (the consumer's step start on the run's monotonic clock minus the
/// message's stamp; see AgeHistogram for the quantiles' resolution).
struct InputAgeStats {
  std::string node, input;
  std::string producer;        ///< "node.output" feeding it
  std::uint64_t count = 0;     ///< messages measured (each once)
  std::uint64_t negative = 0;  ///< of them, stamped after the step started
  double mean_ms = 0.0, p50_ms = 0.0, p90_ms = 0.0, p99_ms = 0.0, max_ms = 0.0;  ///< NaN if none
};

struct RunResult {
  RunStatus status = RunStatus::kCompleted;
  std::string message;       ///< why it stopped, if not completed (or which node ended it)
  bool ended_early = false;  ///< completed before the duration: a node called end_run
  Time sim_time;             ///< time reached
  double wall_seconds = 0.0;
  std::vector<NodeStats> nodes;
  /// Metrics set by nodes plus the engine's own ("engine.*") and, for each
  /// enabled fault, "faults.<name>.applied" (messages or steps it acted
  /// on), sorted by key.
  std::map<std::string, double> metrics;
  std::vector<std::string> metric_conflicts;  ///< keys written by two nodes
  /// Realtime mode: every connected input's message age (graph order, then
  /// the node's inputs in order); empty in sim mode.
  std::vector<InputAgeStats> ages;
};

/// Something an injected fault (the pipeline's `faults:`) did.
struct FaultEvent {
  Time t;              ///< sim time it happened (the tick's time, not a message stamp)
  std::string fault;   ///< the fault's name
  std::string target;  ///< "estimator.lidar" (input), "sim.lidar" (output), "policy" (node)
  /// What it did: "drop", "delay 0.2", "freeze", "spike linear_acceleration[2] +30",
  /// "throw", "overrun 0.05"; for a window without a rate, "begin" and "end (N affected)"
  /// only; "suppressed N events" when a fault acts more than 100 times in a second.
  std::string action;
};

/// Where log lines go.
struct LogSink {
  std::function<void(const std::string& line)> write;  ///< full line, no newline
  LogLevel terminal_level = LogLevel::kWarn;
};

/// Options of one run.
struct EngineOptions {
  LogSink log;
  /// Called every ~0.5% of the run (and at the end) with the sim time reached.
  std::function<void(Time now, Time duration)> progress;
  /// Observers of outputs (the sinks' taps: run.db's recorder, the video,
  /// the bag): each input is
  /// connected to the output `ResolvedRecord` names (indices into the
  /// graph) before the nodes are configured, so a node sees the output as
  /// connected. The inputs must outlive the engine.
  std::vector<std::pair<ResolvedRecord, InputPortImpl*>> taps;
  /// Polled between ticks; true stops the run (Ctrl-C).
  std::function<bool()> interrupted;
  /// Called on the executor's thread about once per `checkpoint_period`
  /// seconds of wall time while the run goes, with the run so far: status
  /// kCompleted, sim_time reached, the node statistics (steps, faults,
  /// overruns, deadline misses; no step timing) and the metrics the nodes
  /// have set so far (those of asynchronous nodes in realtime mode, whose
  /// steps run on worker threads, only at the end). The run recorder
  /// commits run.db from it.
  std::function<void(const RunResult& so_far)> checkpoint;
  double checkpoint_period = 1.0;  ///< s of wall time
  /// Called on the main thread as each fault event happens (in time order
  /// per fault; deterministic in sim mode).
  std::function<void(const FaultEvent&)> fault_event;
  /// The run's folder, what `${run_dir}` stands for in a node's string
  /// parameters (`file: ${run_dir}/map.pcd`); made absolute. Empty: the run
  /// has no folder, and a parameter that names it is a ConfigurationError
  /// located at the parameter.
  std::filesystem::path run_dir;
};

/// A graph instantiated and ready to run. Construction constructs and
/// configures every node (errors are ConfigurationError located at the node).
class Engine {
 public:
  Engine(const ResolvedGraph& graph, EngineOptions opts);
  ~Engine();
  Engine(const Engine&) = delete;
  Engine& operator=(const Engine&) = delete;

  /// Starts every node, runs to the pipeline's duration (or a fault), stops
  /// every node. Call once.
  RunResult run();

  /// Engine internals, for benchmarks: step one tick of the sim executor.
  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace amflow
