#pragma once
/// @file
/// The Node base class and its static description (NodeSpec).
///
/// A node type declares its ports and parameters once, in a static
/// `describe(NodeSpec&)`. The engine reads that description from the plugin's
/// manifest (for `amflow plugins`, validation and docs) without constructing
/// the node, and checks the pipeline against it before the first step. In
/// configure() the node binds typed handles to the declared ports and reads
/// its parameters, by name.
///
/// Lifecycle: construct → configure → start → step ... step → stop → destroy.
/// configure() may throw (ConfigError) with an actionable message; step()
/// should not throw for expected conditions (a throw is a fault, handled by
/// the node's `on_fault` policy) and, in controllers and estimators, must not
/// allocate.

#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "amflow/log.hpp"
#include "amflow/message.hpp"
#include "amflow/params.hpp"
#include "amflow/ports.hpp"
#include "amflow/rng.hpp"
#include "amflow/time.hpp"

#if defined(_WIN32)
#define AMFLOW_EXPORT __declspec(dllexport)
#else
#define AMFLOW_EXPORT __attribute__((visibility("default")))
#endif

namespace amflow {

/// Thrown by a node's configure() (or the engine) for bad configuration. The
/// engine adds the node name and the pipeline location.
class AMFLOW_EXPORT ConfigError : public std::runtime_error {
 public:
  /// `key` names the offending parameter, or is empty.
  ConfigError(std::string key, const std::string& what)
      : std::runtime_error(what), key_(std::move(key)) {}
  explicit ConfigError(const std::string& what) : std::runtime_error(what) {}
  const std::string& key() const { return key_; }

 private:
  std::string key_;
};

/// Declaration of a port.
struct PortSpec {
  std::string name;
  const MessageType* type = nullptr;
  std::string doc;
  InputOptions options;  ///< inputs only
  /// Outputs only: the unit of the fields whose unit is their port's
  /// (OutputOptions::unit).
  std::string unit;
};

/// Static description of a node type: ports, parameters, docs.
class NodeSpec {
 public:
  /// One-paragraph description shown by `amflow plugins`.
  NodeSpec& doc(std::string d) {
    doc_ = std::move(d);
    return *this;
  }
  /// Default activation rate in Hz, used when the pipeline gives none.
  NodeSpec& default_rate(double hz) {
    default_rate_ = hz;
    return *this;
  }

  /// Declares an input port carrying messages of type T.
  template <class T>
  NodeSpec& input(std::string name, std::string doc, InputOptions opts = {}) {
    inputs_.push_back({std::move(name), &message_type<T>(), std::move(doc), opts, {}});
    return *this;
  }
  /// Declares an output port carrying messages of type T; `opts.unit` is the
  /// unit of a msgs::Scalar's value (`{.unit = "s"}`).
  template <class T>
  NodeSpec& output(std::string name, std::string doc, OutputOptions opts = {}) {
    outputs_.push_back(
        {std::move(name), &message_type<T>(), std::move(doc), {}, std::move(opts.unit)});
    return *this;
  }
  /// Declares a parameter with a default value. T is bool, int, double,
  /// std::string or std::vector<double>.
  template <class T>
  ParamBuilder param(std::string name, T default_value, std::string doc) {
    ParamSpec s;
    s.name = std::move(name);
    s.type = ParamTraits<T>::kType;
    s.doc = std::move(doc);
    if constexpr (std::is_same_v<T, int>)
      s.default_value = ParamValue(static_cast<std::int64_t>(default_value));
    else
      s.default_value = ParamValue(std::move(default_value));
    params_.push_back(std::move(s));
    return ParamBuilder(params_.back());
  }
  ParamBuilder param(std::string name, const char* default_value, std::string doc) {
    return param<std::string>(std::move(name), std::string(default_value), std::move(doc));
  }
  /// Declares a parameter the pipeline must set.
  template <class T>
  ParamBuilder required_param(std::string name, std::string doc) {
    ParamSpec s;
    s.name = std::move(name);
    s.type = ParamTraits<T>::kType;
    s.doc = std::move(doc);
    params_.push_back(std::move(s));
    return ParamBuilder(params_.back());
  }

  const std::string& doc() const { return doc_; }
  double default_rate() const { return default_rate_; }
  const std::vector<PortSpec>& inputs() const { return inputs_; }
  const std::vector<PortSpec>& outputs() const { return outputs_; }
  const std::vector<ParamSpec>& params() const { return params_; }

 private:
  std::string doc_;
  double default_rate_ = 0.0;
  std::vector<PortSpec> inputs_, outputs_;
  std::vector<ParamSpec> params_;
};

/// What the engine offers a node. Implemented by the engine.
class Context {
 public:
  virtual ~Context() = default;
  /// The node's name in the pipeline.
  virtual const std::string& node_name() const = 0;
  /// The node's activation rate in Hz, or 0 if it is triggered by an input.
  virtual double rate() const = 0;
  /// The validated value of a declared parameter. @throws ConfigError if
  /// `name` was not declared.
  virtual const ParamValue& param_value(std::string_view name) const = 0;
  /// The framework's port objects, seen through the SDK's port interfaces.
  /// @throws ConfigError if not declared or of another message type.
  virtual InputPort& input_port(std::string_view name, const MessageType& type) = 0;
  virtual OutputPort& output_port(std::string_view name, const MessageType& type) = 0;
  /// Current time: sim time in `sim` mode, time since start in `realtime`.
  virtual Time now() const = 0;
  virtual Logger& log() = 0;
  /// This node's random stream, seeded from the run seed and the node name.
  virtual Rng& rng() = 0;
  /// The run's seed.
  virtual std::uint64_t seed() const = 0;
  /// Records a metric for metrics.json (last value wins). Keys are global to
  /// the run: two nodes writing the same key is an error at the end of the run.
  virtual void set_metric(std::string_view key, double value) = 0;
  /// Resolves a file path given in the pipeline: absolute paths as they are,
  /// relative ones against the folder of the file that set the parameter,
  /// then against AMFLOW_DATA_PATH and the installed data folder.
  virtual std::string resolve_path(std::string_view param_name) const = 0;
  /// Ends the run after the current tick, as completed: the episode reached
  /// its natural end (the task is done, a goal reached). Nodes still get
  /// stop(); metrics.json records the time and the reason. The first
  /// request wins; later ones are ignored. Thread-safe.
  virtual void end_run(std::string_view reason) = 0;
};

/// Base class of every node. Non-copyable; constructed by its plugin's factory.
class Node {
 public:
  Node() = default;
  Node(const Node&) = delete;
  Node& operator=(const Node&) = delete;
  virtual ~Node() = default;

  /// Bind ports, read parameters, allocate. May throw ConfigError.
  virtual void configure() = 0;
  /// Called once after every node is configured, before the first step.
  virtual void start() {}
  /// One activation at time `now` (at the node's rate, or when its trigger
  /// input receives). @note controllers and estimators: no allocation here.
  virtual void step(Time now) = 0;
  /// Called once at the end of the run (also after a fault). Write final
  /// metrics here.
  virtual void stop() {}

  /// Engine use: attaches the context before configure().
  void attach(Context* ctx) { ctx_ = ctx; }

 protected:
  Context& context() const { return *ctx_; }
  const std::string& name() const { return ctx_->node_name(); }
  Logger& log() const { return ctx_->log(); }
  Rng& rng() const { return ctx_->rng(); }
  Time now() const { return ctx_->now(); }
  void set_metric(std::string_view key, double value) const { ctx_->set_metric(key, value); }
  /// See Context::end_run.
  void end_run(std::string_view reason) const { ctx_->end_run(reason); }

  /// Typed parameter value. T must match the declared type (int may read an
  /// int parameter, double may read int or double).
  template <class T>
  T param(std::string_view pname) const {
    const ParamValue& v = ctx_->param_value(pname);
    if constexpr (std::is_same_v<T, int>) {
      return static_cast<int>(get<std::int64_t>(v, pname));
    } else if constexpr (std::is_same_v<T, double>) {
      if (const auto* i = std::get_if<std::int64_t>(&v)) return static_cast<double>(*i);
      return get<double>(v, pname);
    } else {
      return get<T>(v, pname);
    }
  }
  /// Binds the declared input `pname`.
  template <class T>
  Input<T> input(std::string_view pname) const {
    return Input<T>(&ctx_->input_port(pname, message_type<T>()));
  }
  /// Binds the declared output `pname`.
  template <class T>
  Output<T> output(std::string_view pname) const {
    return Output<T>(&ctx_->output_port(pname, message_type<T>()));
  }

 private:
  template <class T>
  static const T& get(const ParamValue& v, std::string_view pname) {
    if (const T* p = std::get_if<T>(&v)) return *p;
    throw ConfigError(std::string(pname), "parameter '" + std::string(pname) + "' read as " +
                                              to_string(ParamTraits<T>::kType) +
                                              " but declared as another type");
  }
  Context* ctx_ = nullptr;
};

}  // namespace amflow
