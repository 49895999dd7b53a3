// The engine: builds a resolved graph into node instances and wired ports,
// then orchestrates a run (start, the executor, stop, the run record).
#include "amflow/framework/engine.hpp"

#include <algorithm>
#include <cmath>

#include "amflow/framework/recorder.hpp"
#include "engine_internal.hpp"

namespace amflow {

// ------------------------------------------------------------ build

/// The runtime of one node: schedule, fault policy, ports; no instance yet.
std::unique_ptr<NodeRuntime> Engine::Impl::make_runtime(const ResolvedNode& r) const {
  const auto& cfg = *graph.pipeline;
  auto rt = std::make_unique<NodeRuntime>();
  rt->plugin = r.type->plugin;
  rt->res = &r;
  rt->name = r.config->name;
  rt->rng = Rng(Rng::derive_seed(cfg.clock.seed, rt->name));
  rt->periodic = r.trigger_input < 0;
  rt->time_every_step = realtime;
  rt->rate = r.rate;
  if (r.rate > 0) {
    const double p = 1e9 / r.rate;
    if (p == std::floor(p)) rt->period_ns = static_cast<std::int64_t>(p);
  }
  rt->trigger = r.trigger_input;
  rt->latency = Time::from_seconds(r.config->latency);
  rt->async = r.config->latency > 0;
  rt->policy = r.config->on_fault;

  rt->stats.name = rt->name;
  rt->stats.type = r.config->type;
  for (const auto& in : r.type->spec.inputs())
    rt->inputs.push_back(std::make_unique<InputPortImpl>(in.name, *in.type, in.options));
  // Outputs are held until the step returns when the node is
  // asynchronous (they appear after its latency) or may keep running
  // after a fault (a step that faults half-way then publishes nothing).
  // Under the default policy, stop, a fault ends the run before anyone
  // reads them, so they go straight to the inputs: no cost.
  rt->deferred = rt->async || rt->policy != FaultPolicy::kStop;
  for (const auto& out : r.type->spec.outputs()) {
    rt->outputs.push_back(std::make_unique<OutputPortImpl>(out.name, *out.type));
    rt->outputs.back()->set_deferred(rt->deferred);
  }
  rt->rejected_seen.assign(rt->outputs.size(), 0);
  if (realtime && rt->async) {
    for (auto& in : rt->inputs) in->enable_locking();
    for (auto& out : rt->outputs) out->enable_locking();
  }
  return rt;
}

/// Constructs the node instance with its plugin's factory.
void Engine::Impl::create_node(NodeRuntime& rt, std::vector<Diagnostic>& diags) const {
  const auto& r = *rt.res;
  const std::string where = "node '" + rt.name + "' (type '" + r.config->type + "' from plugin '" +
                            r.type->plugin->name + "')";
  try {
    rt.node.reset(r.type->info->create());
    if (!rt.node) throw std::runtime_error("the factory returned null");
  } catch (const std::exception& e) {
    diags.push_back(
        {r.config->loc, "nodes." + rt.name, where + ": constructor threw: " + e.what()});
  } catch (...) {
    diags.push_back({r.config->loc, "nodes." + rt.name,
                     where + ": constructor threw a non-standard exception"});
  }
}

/// Connects the edges, and the recorder's taps to the recorded outputs.
void Engine::Impl::wire() {
  if (graph.faults.empty()) {
    for (const auto& e : graph.edges)
      nodes[e.from_node]->outputs[e.from_port]->connect(nodes[e.to_node]->inputs[e.to_port].get());
  } else {
    // Edge faults put an injector where an edge delivers; an output fault's
    // injector is shared by its consumers and connected once.
    std::vector<InputPortImpl*> entry;
    for (const auto& e : graph.edges) entry.push_back(nodes[e.to_node]->inputs[e.to_port].get());
    build_faults(entry);
    for (std::size_t i = 0; i < graph.edges.size(); ++i) {
      auto& out = *nodes[graph.edges[i].from_node]->outputs[graph.edges[i].from_port];
      const auto& subs = out.subscribers();
      if (std::find(subs.begin(), subs.end(), entry[i]) == subs.end()) out.connect(entry[i]);
    }
  }
  for (const auto& e : graph.edges) nodes[e.to_node]->inputs[e.to_port]->set_connected(true);
  if (opts.recorder)
    for (const auto& rec : graph.record) {
      auto& out = *nodes[rec.node]->outputs[rec.port];
      const PortSpec& spec = graph.nodes[rec.node].type->spec.outputs()[rec.port];
      out.connect(&opts.recorder->add(rec.topic, out.type(), spec.unit));
    }
  for (const auto& [rec, in] : opts.taps) nodes[rec.node]->outputs[rec.port]->connect(in);
}

/// Realtime mode: one age probe per connected input whose type has a stamp
/// (every message type has one: message_type<T>() reads T::stamp; a type
/// made by hand without one is skipped), in the node's input order.
void Engine::Impl::build_age_probes() {
  for (std::size_t n = 0; n < nodes.size(); ++n) {
    NodeRuntime& rt = *nodes[n];
    for (std::size_t i = 0; i < rt.inputs.size(); ++i) {
      InputPortImpl& in = *rt.inputs[i];
      if (!in.connected() || in.type().stamp == nullptr) continue;
      std::string producer;
      for (const auto& e : graph.edges) {
        if (e.to_node != static_cast<int>(n) || e.to_port != static_cast<int>(i)) continue;
        if (!producer.empty()) producer += ",";
        producer += nodes[e.from_node]->name + "." + nodes[e.from_node]->outputs[e.from_port]->name();
      }
      rt.ages.push_back(AgeProbe{&in, 0, std::move(producer), {}});
    }
  }
}

/// Runs the node's configure(), locating its errors in the pipeline.
void Engine::Impl::configure_node(NodeRuntime& rt, std::vector<Diagnostic>& diags) {
  rt.node->attach(rt.ctx.get());
  const auto& r = *rt.res;
  try {
    rt.node->configure();
  } catch (const ConfigError& e) {
    const auto lit = r.param_locs.find(e.key());
    const Loc loc = lit != r.param_locs.end() ? lit->second : r.config->loc;
    diags.push_back({loc, "nodes." + rt.name + (e.key().empty() ? "" : ".params." + e.key()),
                     "configure failed: " + std::string(e.what())});
  } catch (const std::exception& e) {
    diags.push_back(
        {r.config->loc, "nodes." + rt.name, "configure failed: " + std::string(e.what())});
  } catch (...) {
    diags.push_back(
        {r.config->loc, "nodes." + rt.name, "configure threw a non-standard exception"});
  }
}

void Engine::Impl::build() {
  realtime = graph.pipeline->clock.mode == ClockMode::kRealtime;
  end = Time::from_seconds(graph.pipeline->clock.duration);
  std::vector<Diagnostic> diags;
  for (const auto& r : graph.nodes) {
    auto rt = make_runtime(r);
    rt->ctx = std::make_unique<NodeContext>(*this, *rt);
    rt->logger = std::make_unique<NodeLogger>(opts.log, rt->name, rt->now);
    create_node(*rt, diags);
    nodes.push_back(std::move(rt));
  }
  if (!diags.empty()) throw ConfigurationError(diags);
  wire();
  if (realtime) build_age_probes();
  for (auto& rt : nodes) configure_node(*rt, diags);
  if (!diags.empty()) throw ConfigurationError(diags);
  for (int i : graph.order) {
    order.push_back(nodes[i].get());
    if (!nodes[i]->periodic) triggered.push_back(nodes[i].get());
  }
}

// ------------------------------------------------------------ run

void Engine::Impl::start_nodes() {
  for (auto& rt : nodes) {
    try {
      rt->node->start();
    } catch (const std::exception& ex) {
      fault(*this, *rt, Time{}, std::string("start threw: ") + ex.what());
      if (rt->policy != FaultPolicy::kStop) rt->disabled = true;
    }
  }
}

void Engine::Impl::stop_nodes() {
  for (auto& rt : nodes) {
    rt->now = result.sim_time;
    try {
      rt->node->stop();
    } catch (const std::exception& ex) {
      rt->logger->write(LogLevel::kError, std::string("stop threw: ") + ex.what());
    }
  }
}

Engine::Engine(const ResolvedGraph& graph, EngineOptions opts)
    : impl_(std::make_unique<Impl>(graph, std::move(opts))) {
  impl_->build();
}

Engine::~Engine() {
  if (impl_) stop_workers(*impl_);
}

RunResult Engine::run() {
  Impl& e = *impl_;
  e.start_nodes();
  e.wall_start = std::chrono::steady_clock::now();
  e.next_checkpoint = e.wall_start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                         std::chrono::duration<double>(e.opts.checkpoint_period));
  const std::uint64_t cycles_start = cycles();
  if (!e.stop) {
    if (e.realtime)
      run_realtime(e);
    else
      run_sim(e);
  }
  e.result.wall_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - e.wall_start).count();
  fold_step_timing(e, cycles_start);
  e.stop_nodes();
  if (e.opts.progress) e.opts.progress(e.result.sim_time, e.end);
  assemble_run_record(e);
  e.finish_faults();
  return e.result;
}

}  // namespace amflow
