#pragma once
/// @file
/// The framework's side of sinks (sdk: amflow/sink.hpp): a run's sinks, the
/// context each one sees, and the taps that carry messages to them.

#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "amflow/framework/graph.hpp"
#include "amflow/framework/ports_impl.hpp"
#include "amflow/sink.hpp"

namespace amflow {

/// How one sink ended.
struct SinkOutcome {
  std::string name;
  SinkReport report;
  bool failed = false;  ///< finish() threw; `error` says why
  std::string error;
};

/// The sinks of one run, in the order they were added.
class SinkHost {
 public:
  /// Where the sinks write, and how a line reaches the run's log.txt.
  SinkHost(const ResolvedGraph& g, std::filesystem::path run_dir,
           std::function<void(const std::string&)> log);
  ~SinkHost();
  SinkHost(const SinkHost&) = delete;
  SinkHost& operator=(const SinkHost&) = delete;

  /// Adds a sink with its options (name -> text as given; every declared
  /// option not given takes its default). @throws SinkOptionError for an
  /// option `spec` does not declare (naming the valid ones) or a value
  /// outside its choices.
  void add(std::string name, std::shared_ptr<Sink> sink, const SinkSpec& spec,
           const std::map<std::string, std::string>& options);
  /// Opens every sink in order (each taps what it records) and appends their
  /// taps to `taps` (EngineOptions::taps). A sink's exception propagates
  /// (SinkOptionError: invalid input; others: it cannot write), with the
  /// sinks opened before it finished.
  void open(std::vector<std::pair<ResolvedRecord, InputPortImpl*>>& taps);
  /// Finishes every opened sink (in order), each once; failures are caught
  /// and reported in the outcome.
  std::vector<SinkOutcome> finish(Time end);

  /// Every output of the graph as sinks see them (graph node order).
  static std::vector<SinkOutput> outputs_of(const ResolvedGraph& g);

 private:
  struct Entry;
  const ResolvedGraph& g_;
  std::filesystem::path dir_;
  std::function<void(const std::string&)> log_;
  std::vector<SinkOutput> outputs_;
  std::vector<std::unique_ptr<Entry>> entries_;
};

}  // namespace amflow
