// Engine overhead: the cost of one edge delivery through the plugin boundary
// (the SDK's port interfaces, implemented in the framework) against the
// inline delivery the SDK headers had before (ABI 2, frozen in
// abi2_ports.hpp as the baseline), and of one tick of a 10-node 1 kHz
// pipeline of trivial nodes against a hand-written loop that calls the same
// nodes' step() directly on the same ports. Results: docs/benchmarks.md.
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

// The BM_EdgeDelivery* pairs' baseline, ABI 2's inline ports (after the
// SDK's headers, where the copy stood before it had a file of its own).
#include "abi2_ports.hpp"

namespace fs = std::filesystem;
using namespace amflow;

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
