// Engine overhead: the cost of one edge delivery through the plugin boundary
// (the SDK's port interfaces, implemented in the framework) against the
// inline delivery the SDK headers had before (ABI 2, copied below as the
// baseline), and of one tick of a 10-node 1 kHz pipeline of trivial nodes
// against a hand-written loop that calls the same nodes' step() directly on
// the same ports. Results: docs/benchmarks.md.
//
//   taskset -c 1 build/bin/bench_engine --benchmark_repetitions=5
//   --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <cassert>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <string_view>

#include "amflow/framework/engine.hpp"
#include "amflow/framework/graph.hpp"
#include "amflow/framework/pipeline.hpp"
#include "amflow/framework/plugin_registry.hpp"
#include "amflow/framework/ports_impl.hpp"
#include "amflow/msgs/scalar.hpp"

namespace fs = std::filesystem;
using namespace amflow;

// ---------------------------------------------------------------- baseline

// The delivery code as it was inline in sdk/include/amflow/ports.hpp at SDK
// ABI 2 (compiled into every plugin), unchanged but for the namespace: the
// baseline of the BM_EdgeDelivery* pairs.
namespace legacy {
using amflow::InputOptions;
using amflow::MessageType;
namespace detail = amflow::detail;

/// An input port (engine-owned). Keeps the latest message and, optionally, a
/// bounded queue. @note deliver() and the readers are real-time safe: no
/// allocation once constructed.
class InputBase {
 public:
  InputBase(std::string name, const MessageType& type, InputOptions opts)
      : name_(std::move(name)), type_(&type), opts_(opts), ring_(opts.queue) {}
  InputBase(const InputBase&) = delete;
  InputBase& operator=(const InputBase&) = delete;
  virtual ~InputBase() = default;

  const std::string& name() const { return name_; }
  const MessageType& type() const { return *type_; }
  const InputOptions& options() const { return opts_; }

  /// Stores a message (called by the connected output).
  void deliver(const std::shared_ptr<const void>& msg) {
    deliver(std::shared_ptr<const void>(msg));
  }
  /// Stores a message, taking over the caller's reference.
  virtual void deliver(std::shared_ptr<const void>&& msg) {
    std::unique_lock lock = maybe_lock();
    if (!ring_.empty()) push_queue(msg);
    latest_ = std::move(msg);
    ++seq_;
  }

 private:
  void push_queue(const std::shared_ptr<const void>& msg) {
    if (count_ == ring_.size()) {
      head_ = (head_ + 1) % ring_.size();
      --count_;
      ++dropped_;
    }
    ring_[(head_ + count_) % ring_.size()] = msg;
    ++count_;
  }

 public:
  /// Latest message, or null if none arrived yet.
  std::shared_ptr<const void> latest_erased() const {
    std::unique_lock lock = maybe_lock();
    return latest_;
  }
  /// Oldest queued message (queue mode), or null if the queue is empty.
  std::shared_ptr<const void> pop_erased() {
    std::unique_lock lock = maybe_lock();
    if (count_ == 0) return nullptr;
    std::shared_ptr<const void> m = std::move(ring_[head_]);
    head_ = (head_ + 1) % ring_.size();
    --count_;
    return m;
  }
  /// Number of queued messages (queue mode).
  std::size_t queued() const {
    std::unique_lock lock = maybe_lock();
    return count_;
  }
  /// True if a message arrived since the node's previous step.
  bool updated() const { return seq_ != seen_; }
  /// Messages received so far.
  std::uint64_t received() const { return seq_; }
  /// Messages dropped from a full queue.
  std::uint64_t dropped() const { return dropped_; }
  /// Whether an edge feeds this input.
  bool connected() const { return connected_; }

  // Engine interface.
  void set_connected(bool c) { connected_ = c; }
  void mark_seen() { seen_ = seq_; }
  /// Guards the port with a mutex (inputs of nodes running on worker threads).
  void enable_locking() { mutex_ = std::make_unique<std::mutex>(); }

 private:
  std::unique_lock<std::mutex> maybe_lock() const {
    return mutex_ ? std::unique_lock<std::mutex>(*mutex_) : std::unique_lock<std::mutex>();
  }
  std::string name_;
  const MessageType* type_;
  InputOptions opts_;
  std::shared_ptr<const void> latest_;
  std::vector<std::shared_ptr<const void>> ring_;
  std::size_t head_ = 0, count_ = 0;
  std::uint64_t seq_ = 0, seen_ = 0, dropped_ = 0;
  bool connected_ = false;
  mutable std::unique_ptr<std::mutex> mutex_;
};

/// An output port (engine-owned): fans a message out to the connected inputs.
class OutputBase {
 public:
  OutputBase(std::string name, const MessageType& type) : name_(std::move(name)), type_(&type) {}
  OutputBase(const OutputBase&) = delete;
  OutputBase& operator=(const OutputBase&) = delete;
  virtual ~OutputBase() = default;

  const std::string& name() const { return name_; }
  const MessageType& type() const { return *type_; }

  /// Sends a message to every connected input (or holds it, for a node whose
  /// outputs the engine delays to model compute latency). A message of a
  /// guarded type (commands) with a non-finite field is not sent: it is
  /// counted, remembered for the engine's fault report, and false returned.
  bool publish_erased(std::shared_ptr<const void> msg) {
    if (type_->guard_finite) {
      detail::FiniteCheck check;
      type_->visit(msg.get(), check);
      if (!check.ok) {
        ++rejected_;
        rejected_field_ = check.bad_field;
        rejected_index_ = check.bad_index;
        return false;
      }
    }
    ++published_;
    if (deferred_) {
      if (locking_) {
        std::lock_guard lock(pending_mutex_);
        pending_.push_back(std::move(msg));
      } else {
        pending_.push_back(std::move(msg));
      }
      return true;
    }
    deliver_now(msg);
    return true;
  }

  /// Delivers to the connected inputs immediately (engine use).
  void deliver_now(const std::shared_ptr<const void>& msg) {
    for (InputBase* in : subscribers_) in->deliver(msg);
  }

  std::uint64_t published() const { return published_; }
  std::uint64_t rejected() const { return rejected_; }
  std::string_view rejected_field() const { return rejected_field_; }
  std::size_t rejected_index() const { return rejected_index_; }

  // Engine interface.
  void connect(InputBase* in) { subscribers_.push_back(in); }
  const std::vector<InputBase*>& subscribers() const { return subscribers_; }
  void set_deferred(bool d) {
    deferred_ = d;
    pending_.reserve(16);
  }
  /// Guards the held messages with a mutex (outputs of nodes that run on a
  /// worker thread).
  void enable_locking() { locking_ = true; }
  /// Moves held messages into `out` (appends).
  void take_pending(std::vector<std::shared_ptr<const void>>& out) {
    std::unique_lock lock(pending_mutex_, std::defer_lock);
    if (locking_) lock.lock();
    for (auto& m : pending_) out.push_back(std::move(m));
    pending_.clear();
  }
  /// Delivers (or, if `deliver` is false, drops) the held messages.
  void flush(bool deliver) {
    std::unique_lock lock(pending_mutex_, std::defer_lock);
    if (locking_) lock.lock();
    if (deliver && !subscribers_.empty()) {
      const std::size_t last = subscribers_.size() - 1;
      for (auto& m : pending_) {
        for (std::size_t i = 0; i < last; ++i) subscribers_[i]->deliver(m);
        subscribers_[last]->deliver(std::move(m));  // saves a reference-count round trip
      }
    }
    pending_.clear();
  }
  void clear_rejected() { rejected_field_ = {}; }

 private:
  std::string name_;
  const MessageType* type_;
  std::vector<InputBase*> subscribers_;
  bool deferred_ = false;
  bool locking_ = false;
  std::mutex pending_mutex_;
  std::vector<std::shared_ptr<const void>> pending_;
  std::uint64_t published_ = 0, rejected_ = 0;
  std::string_view rejected_field_;
  std::size_t rejected_index_ = 0;
};

/// A node's typed handle on one of its inputs.
template <class T>
class Input {
 public:
  Input() = default;
  explicit Input(InputBase* base) : base_(base) {}
  /// Latest message, or null if none arrived yet. @note real-time safe.
  std::shared_ptr<const T> latest() const {
    return std::static_pointer_cast<const T>(base().latest_erased());
  }
  /// Oldest queued message (needs InputOptions::queue > 0), or null.
  std::shared_ptr<const T> pop() { return std::static_pointer_cast<const T>(base().pop_erased()); }
  std::size_t queued() const { return base().queued(); }
  /// True if a message arrived since this node's previous step.
  bool updated() const { return base().updated(); }
  bool connected() const { return base().connected(); }
  std::uint64_t received() const { return base().received(); }
  std::uint64_t dropped() const { return base().dropped(); }
  bool valid() const { return base_ != nullptr; }

 private:
  InputBase& base() const {
    assert(base_ && "Input used before configure() bound it");
    return *base_;
  }
  InputBase* base_ = nullptr;
};

/// A node's typed handle on one of its outputs, with a small pool of messages
/// so that a steady publisher does not allocate: loan() hands out a message no
/// one else holds any more.
template <class T>
class Output {
 public:
  static constexpr std::size_t kPoolSize = 16;
  Output() = default;
  explicit Output(OutputBase* base) : base_(base) { pool_.reserve(kPoolSize); }

  /// A message to fill and publish. Its fields hold whatever the previous use
  /// left (capacity of vectors included): overwrite all of them.
  /// @note real-time safe after the first kPoolSize loans in flight.
  std::shared_ptr<T> loan() {
    for (auto& m : pool_)
      if (m.use_count() == 1) return m;
    if (pool_.size() < kPoolSize) {
      pool_.push_back(std::make_shared<T>());
      return pool_.back();
    }
    return std::make_shared<T>();
  }
  /// Publishes a message. Returns false if it was refused (non-finite command).
  bool publish(std::shared_ptr<const T> msg) {
    assert(base_ && "Output used before configure() bound it");
    return base_->publish_erased(std::static_pointer_cast<const void>(std::move(msg)));
  }
  /// Copies `msg` into a loaned message and publishes it.
  bool publish(const T& msg) {
    auto m = loan();
    *m = msg;
    return publish(std::shared_ptr<const T>(std::move(m)));
  }
  bool connected() const { return base_ && !base_->subscribers().empty(); }
  bool valid() const { return base_ != nullptr; }

 private:
  OutputBase* base_ = nullptr;
  std::vector<std::shared_ptr<T>> pool_;
};

}  // namespace legacy

namespace {

// ---------------------------------------------------------------- edges

// Baseline: the ABI 2 inline ports.
void BM_EdgeDeliveryInlineAbi2(benchmark::State& state) {
  legacy::OutputBase out("out", message_type<msgs::Scalar>());
  legacy::InputBase in("in", message_type<msgs::Scalar>(), {});
  out.connect(&in);
  legacy::Output<msgs::Scalar> h(&out);
  double v = 0;
  for (auto _ : state) {
    auto m = h.loan();
    m->value = v;
    v += 1;
    h.publish(std::move(m));
    benchmark::DoNotOptimize(in.latest_erased());
  }
  state.counters["deliveries/s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_EdgeDeliveryInlineAbi2);

// The plugin's typed handles, through the SDK interfaces, into the
// framework's port objects; read back through the interface as a node does.
void BM_EdgeDelivery(benchmark::State& state) {
  OutputPortImpl out("out", message_type<msgs::Scalar>());
  InputPortImpl in("in", message_type<msgs::Scalar>(), {});
  out.connect(&in);
  Output<msgs::Scalar> h(&out);
  const Input<msgs::Scalar> r(&in);
  double v = 0;
  for (auto _ : state) {
    auto m = h.loan();
    m->value = v;
    v += 1;
    h.publish(std::move(m));
    benchmark::DoNotOptimize(r.latest());
  }
  state.counters["deliveries/s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_EdgeDelivery);

// Baseline of the held path, ABI 2 inline ports.
void BM_EdgeDeliveryHeldInlineAbi2(benchmark::State& state) {
  legacy::OutputBase out("out", message_type<msgs::Scalar>());
  legacy::InputBase in("in", message_type<msgs::Scalar>(), {});
  out.connect(&in);
  out.set_deferred(true);
  legacy::Output<msgs::Scalar> h(&out);
  std::vector<std::shared_ptr<const void>> scratch;
  scratch.reserve(16);
  for (auto _ : state) {
    auto m = h.loan();
    m->value = 1.0;
    h.publish(std::move(m));
    scratch.clear();
    out.take_pending(scratch);
    for (auto& x : scratch) out.deliver_now(x);
    benchmark::DoNotOptimize(in.latest_erased());
  }
}
BENCHMARK(BM_EdgeDeliveryHeldInlineAbi2);

// The engine's path: held while the step runs, then delivered.
void BM_EdgeDeliveryHeld(benchmark::State& state) {
  OutputPortImpl out("out", message_type<msgs::Scalar>());
  InputPortImpl in("in", message_type<msgs::Scalar>(), {});
  out.connect(&in);
  out.set_deferred(true);
  Output<msgs::Scalar> h(&out);
  const Input<msgs::Scalar> r(&in);
  std::vector<std::shared_ptr<const void>> scratch;
  scratch.reserve(16);
  for (auto _ : state) {
    auto m = h.loan();
    m->value = 1.0;
    h.publish(std::move(m));
    scratch.clear();
    out.take_pending(scratch);
    for (auto& x : scratch) out.deliver_now(x);
    benchmark::DoNotOptimize(r.latest());
  }
}
BENCHMARK(BM_EdgeDeliveryHeld);

// ---------------------------------------------------------------- 10 nodes

constexpr int kNodes = 10;
constexpr double kSeconds = 10.0;  // 10,000 ticks per run

// `fault`: one edge fault in the middle of the chain, enabled, whose window
// holds only the last tick: what an injector costs a message it lets pass.
fs::path pipeline_file(bool fault = false) {
  const fs::path p = fs::temp_directory_path() /
                     (fault ? "amflow-bench-chain-fault.yaml" : "amflow-bench-chain.yaml");
  std::ofstream f(p);
  f << "amflow: 2\nplugins: [basic]\nclock: { duration: " << kSeconds << " }\nnodes:\n";
  f << "  n0: { type: signal_generator, rate: 1000, params: { waveform: constant } }\n";
  for (int i = 1; i < kNodes; ++i)
    f << "  n" << i << ": { type: gain, rate: 1000, params: { k: 1.0001 }, inputs: { in: n"
      << (i - 1) << (i == 1 ? ".signal" : ".out") << " } }\n";
  if (fault) f << "faults:\n  late: { input: n5.in, kind: drop, window: [9.999, 10] }\n";
  return p;
}

struct Chain {
  PipelineConfig cfg;
  std::unique_ptr<PluginRegistry> reg;
  ResolvedGraph graph;
  explicit Chain(bool fault = false) {
    cfg = load_pipeline(pipeline_file(fault));
    reg = std::make_unique<PluginRegistry>(std::vector<fs::path>{AMFLOW_BUILD_PLUGIN_DIR});
    graph = resolve_graph(cfg, *reg);
  }
};

void BM_Engine10Nodes1kHz(benchmark::State& state) {
  Chain c;
  for (auto _ : state) {
    state.PauseTiming();
    auto e = std::make_unique<Engine>(c.graph, EngineOptions{});
    state.ResumeTiming();
    benchmark::DoNotOptimize(e->run());
    state.PauseTiming();
    e.reset();
    state.ResumeTiming();
  }
  state.counters["s/tick"] =
      benchmark::Counter(kSeconds * 1000.0, benchmark::Counter::kIsIterationInvariantRate |
                                                benchmark::Counter::kInvert);
}
BENCHMARK(BM_Engine10Nodes1kHz)->Unit(benchmark::kMillisecond);

// The same chain with one enabled edge fault that lets every message but
// the last pass: the injector's cost per message (docs/benchmarks.md).
void BM_Engine10Nodes1kHzOneFaultedEdge(benchmark::State& state) {
  Chain c(true);
  for (auto _ : state) {
    state.PauseTiming();
    auto e = std::make_unique<Engine>(c.graph, EngineOptions{});
    state.ResumeTiming();
    benchmark::DoNotOptimize(e->run());
    state.PauseTiming();
    e.reset();
    state.ResumeTiming();
  }
  state.counters["s/tick"] =
      benchmark::Counter(kSeconds * 1000.0, benchmark::Counter::kIsIterationInvariantRate |
                                                benchmark::Counter::kInvert);
}
BENCHMARK(BM_Engine10Nodes1kHzOneFaultedEdge)->Unit(benchmark::kMillisecond);

// The baseline: the same node objects from the same plugin, wired by hand
// to the same port classes, stepped by a plain loop.
class BareContext final : public Context {
 public:
  BareContext(const NodeTypeEntry& t, std::string name) : type_(t), name_(std::move(name)) {
    for (const auto& p : t.spec.params()) params_[p.name] = *p.default_value;
    for (const auto& in : t.spec.inputs())
      inputs.push_back(std::make_unique<InputPortImpl>(in.name, *in.type, in.options));
    for (const auto& out : t.spec.outputs())
      outputs.push_back(std::make_unique<OutputPortImpl>(out.name, *out.type));
  }
  const std::string& node_name() const override { return name_; }
  double rate() const override { return 1000.0; }
  const ParamValue& param_value(std::string_view n) const override {
    return params_.find(n)->second;
  }
  InputPort& input_port(std::string_view n, const MessageType&) override {
    for (auto& i : inputs)
      if (i->name() == n) return *i;
    throw std::runtime_error("no input");
  }
  OutputPort& output_port(std::string_view n, const MessageType&) override {
    for (auto& o : outputs)
      if (o->name() == n) return *o;
    throw std::runtime_error("no output");
  }
  Time now() const override { return now_; }
  Logger& log() override { throw std::runtime_error("unused"); }
  Rng& rng() override { return rng_; }
  std::uint64_t seed() const override { return 0; }
  void set_metric(std::string_view, double) override {}
  std::string resolve_path(std::string_view) const override { return ""; }
  void end_run(std::string_view) override {}
  std::vector<std::unique_ptr<InputPortImpl>> inputs;
  std::vector<std::unique_ptr<OutputPortImpl>> outputs;
  Time now_;

 private:
  const NodeTypeEntry& type_;
  std::string name_;
  std::map<std::string, ParamValue, std::less<>> params_;
  Rng rng_;
};

void BM_HandLoop10Nodes1kHz(benchmark::State& state) {
  Chain c;
  for (auto _ : state) {
    state.PauseTiming();
    std::vector<std::unique_ptr<BareContext>> ctx;
    std::vector<std::unique_ptr<Node>> nodes;
    for (int i = 0; i < kNodes; ++i) {
      const auto& t = *c.graph.nodes[i].type;
      ctx.push_back(std::make_unique<BareContext>(t, "n" + std::to_string(i)));
      if (i > 0) ctx[i - 1]->outputs[0]->connect(ctx[i]->inputs[0].get());
      nodes.emplace_back(t.info->create());
      nodes.back()->attach(ctx.back().get());
      nodes.back()->configure();
    }
    state.ResumeTiming();
    const std::int64_t ticks = static_cast<std::int64_t>(kSeconds * 1000.0);
    for (std::int64_t k = 0; k < ticks; ++k) {
      const Time t = activation_time(k, 1000.0);
      for (int i = 0; i < kNodes; ++i) {
        ctx[i]->now_ = t;
        nodes[i]->step(t);
        for (auto& in : ctx[i]->inputs) in->mark_seen();
      }
    }
    state.PauseTiming();
    nodes.clear();
    ctx.clear();
    state.ResumeTiming();
  }
  state.counters["s/tick"] =
      benchmark::Counter(kSeconds * 1000.0, benchmark::Counter::kIsIterationInvariantRate |
                                                benchmark::Counter::kInvert);
}
BENCHMARK(BM_HandLoop10Nodes1kHz)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
