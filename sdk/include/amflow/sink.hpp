#pragma once
/// @file
/// Sinks: whatever taps a run's outputs and writes them somewhere (run.db,
/// the episode video, a ROS bag). The framework has its own (run.db and
/// `--video`); a plugin contributes more, as it contributes commands:
///
/// ```cpp
/// #include <amflow/sink.hpp>
/// class CsvSink : public amflow::Sink {
///  public:
///   static void describe(amflow::SinkSpec& s) {
///     s.doc("Write the chosen outputs as CSV files in the run folder");
///     s.option("outputs", "", "NODE.OUTPUT,... to write (default: the record: ones)");
///   }
///   void open(amflow::SinkContext& ctx) override { ... ctx.tap(i) ... }
///   void on_message(std::size_t tap, std::shared_ptr<const void> msg) override { ... }
///   amflow::SinkReport finish(amflow::Time end) override { ... }
/// };
/// AMFLOW_PLUGIN(my_plugin, "1.0.0", ...)
/// AMFLOW_PLUGIN_SINKS(amflow::sink<CsvSink>("csv"));
/// ```
///
/// `amflow run` (and `compare`, for every run it starts) then has the flag
/// `--csv` that turns the sink on and, per option, `--csv-OPTION VALUE`
/// (`--csv-outputs sim.imu,sim.mocap`). The macro defines the C-linkage data
/// symbol `amflow_plugin_sinks` next to the plugin's manifest, whose ABI,
/// compiler and standard-library checks apply to its sinks too; the
/// framework reads the table without calling anything until a run asks for
/// the sink.
///
/// Lifecycle, in the run's order: construct -> open() (before the nodes are
/// configured: choose and tap outputs, create files, start threads or
/// processes) -> on_message() for every message a tapped output publishes
/// -> finish() after the last step (also after a fault or an interruption).
/// A sink that cannot work says so from open(): a SinkOptionError for a
/// mistake in its options (the run is refused, exit status 2), any other
/// exception when it cannot write (exit status 1). Nothing has run then.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "amflow/message.hpp"
#include "amflow/params.hpp"
#include "amflow/plugin.hpp"
#include "amflow/time.hpp"

namespace amflow {

/// One output of the run's pipeline, as a sink sees it.
struct SinkOutput {
  std::string node;                   ///< the node's name ("sim")
  std::string port;                   ///< the output's name ("imu")
  std::size_t port_index = 0;         ///< its place among the node's outputs (0, 1, ...)
  std::string node_type;              ///< the node's type ("mujoco_sim")
  const MessageType* type = nullptr;  ///< never null
  bool feeds_node = false;            ///< connected to at least one node's input
  bool recorded = false;              ///< listed in the pipeline's `record:`
  /// "node.port", as in `record:`.
  std::string topic() const { return node + "." + port; }
};

/// What the run offers a sink. Implemented by the framework; valid from
/// open() to the end of finish().
class SinkContext {
 public:
  virtual ~SinkContext() = default;
  /// The run folder (it exists): where the sink writes its files.
  virtual const std::filesystem::path& run_dir() const = 0;
  /// Realtime mode: on_message() must then never wait for room.
  virtual bool realtime() const = 0;
  /// The pipeline's name, the variant ("" if none) and the run's seed.
  virtual const std::string& pipeline_name() const = 0;
  virtual const std::string& variant() const = 0;
  virtual std::uint64_t seed() const = 0;
  /// Every output of every node: the recorded ones first (in the order of
  /// `record:`), then those that feed a node (in the order of the inputs
  /// that name them), then the others.
  virtual const std::vector<SinkOutput>& outputs() const = 0;
  /// A node's resolved parameter (defaults filled in), or null if there is
  /// no such node or parameter.
  virtual const ParamValue* node_param(std::string_view node, std::string_view param) const = 0;
  /// One of the sink's options (declared in its describe()), as the user set
  /// it or its default. @throws SinkOptionError if `name` was not declared.
  virtual const ParamValue& option(std::string_view name) const = 0;
  /// Appends a line to the run's log.txt.
  virtual void log(const std::string& line) = 0;
  /// Taps output `index` of outputs(): from now on every message it
  /// publishes reaches on_message(id, msg), where id is what this returns
  /// (0, 1, ... in the order of the calls). Only during open().
  /// @throws std::out_of_range for an index past outputs().
  virtual std::size_t tap(std::size_t index) = 0;
};

/// A mistake in a sink's options: the run is refused (exit status 2).
/// `option` names the option ("topics"), the message says what is valid.
class SinkOptionError : public std::runtime_error {
 public:
  SinkOptionError(std::string option, const std::string& message)
      : std::runtime_error(message), option_(std::move(option)) {}
  const std::string& option() const { return option_; }

 private:
  std::string option_;
};

/// What a sink reports when it has finished.
struct SinkReport {
  /// One line for the run's summary and log.txt ("bag: RUN/run.bag, 1234
  /// messages from 12 outputs, 52.6 MB (lz4), 0.41 s writing").
  std::string line;
  /// Anything the user should know (messages not written, and why); each
  /// goes to the terminal and to log.txt.
  std::vector<std::string> warnings;
};

/// Static description of a sink: its documentation and options.
class SinkSpec {
 public:
  /// One paragraph, shown by `amflow run --help` beside the flag.
  SinkSpec& doc(std::string d) {
    doc_ = std::move(d);
    return *this;
  }
  /// Declares a text option with its default (`--NAME-OPTION VALUE`).
  /// `choices`, when not empty, lists the valid values.
  SinkSpec& option(std::string name, std::string default_value, std::string doc,
                   std::vector<std::string> choices = {}) {
    ParamSpec s;
    s.name = std::move(name);
    s.type = ParamType::kString;
    s.doc = std::move(doc);
    s.default_value = ParamValue(std::move(default_value));
    s.choices = std::move(choices);
    options_.push_back(std::move(s));
    return *this;
  }
  const std::string& doc() const { return doc_; }
  const std::vector<ParamSpec>& options() const { return options_; }

 private:
  std::string doc_;
  std::vector<ParamSpec> options_;
};

/// Base class of every sink. Non-copyable; one instance per run.
class Sink {
 public:
  Sink() = default;
  Sink(const Sink&) = delete;
  Sink& operator=(const Sink&) = delete;
  virtual ~Sink() = default;

  /// Before the nodes are configured: reads its options, taps the outputs it
  /// records, opens what it writes. @throws SinkOptionError, or another
  /// exception when it cannot write (see the file comment).
  virtual void open(SinkContext& ctx) = 0;
  /// A message of tap `tap`, on the publishing node's thread (a worker's, for
  /// an asynchronous node). Keep the reference and leave the work to a
  /// thread: a publisher must not wait on a file. Must not throw.
  virtual void on_message(std::size_t tap, std::shared_ptr<const void> msg) = 0;
  /// After the last step, on the run's thread: writes what is left and
  /// closes. `end` is the time the run reached. @throws std::runtime_error
  /// if writing failed (the run's exit status is then 1; what was written is
  /// kept).
  virtual SinkReport finish(Time end) = 0;
};

/// One sink type of a plugin. Plain C layout.
struct SinkTypeInfo {
  const char* name;                  ///< the flag: `--name`; lower case, digits, '-'
  void (*describe)(SinkSpec& spec);  ///< fills the static description
  Sink* (*create)();                 ///< new instance; the framework deletes it
};

inline constexpr std::uint32_t kSinkTableMagic = 0x414d4653u;  // "AMFS"
/// Layout version of SinkTable/SinkTypeInfo.
inline constexpr std::uint32_t kSinkTableVersion = 1u;

/// The table `amflow_plugin_sinks`. Plain C layout; `magic` and `version`
/// never move.
struct SinkTable {
  std::uint32_t magic;
  std::uint32_t version;
  std::uint32_t num_sinks;
  const SinkTypeInfo* sinks;
};

namespace detail {
template <class T>
Sink* create_sink() {
  return new T();
}
}  // namespace detail

/// The SinkTypeInfo of sink class T (which has `static void describe(SinkSpec&)`).
template <class T>
constexpr SinkTypeInfo sink(const char* name) {
  return SinkTypeInfo{name, &T::describe, &detail::create_sink<T>};
}

}  // namespace amflow

/// Exports the plugin's sinks. Use at most once per plugin, at namespace
/// scope, in addition to AMFLOW_PLUGIN.
/// @param ... one amflow::sink<T>("name") per sink
#define AMFLOW_PLUGIN_SINKS(...)                                                \
  namespace {                                                                   \
  constexpr ::amflow::SinkTypeInfo amflow_plugin_sink_infos_[] = {__VA_ARGS__}; \
  }                                                                             \
  extern "C" AMFLOW_EXPORT const ::amflow::SinkTable amflow_plugin_sinks;       \
  extern "C" AMFLOW_EXPORT const ::amflow::SinkTable amflow_plugin_sinks = {    \
      ::amflow::kSinkTableMagic, ::amflow::kSinkTableVersion,                   \
      static_cast<std::uint32_t>(sizeof(amflow_plugin_sink_infos_) /            \
                                 sizeof(amflow_plugin_sink_infos_[0])),         \
      amflow_plugin_sink_infos_}
