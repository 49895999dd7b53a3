// A node's runtime (node_runtime.hpp): built from its resolved node, then
// changed only through its methods.
#include "node_runtime.hpp"

#include <cmath>

#include "engine_internal.hpp"

namespace amflow {

NodeRuntime::NodeRuntime(const ResolvedNode& r, std::size_t index, std::uint64_t run_seed,
                         bool realtime)
    : plugin_(r.type->plugin) {
  setup_.res = &r;
  setup_.index = index;
  setup_.name = r.config->name;
  rng_ = Rng(Rng::derive_seed(run_seed, setup_.name));
  setup_.periodic = r.trigger_input < 0;
  timing_.every_step = realtime;
  setup_.rate = r.rate;
  if (r.rate > 0) {
    const double p = 1e9 / r.rate;
    if (p == std::floor(p)) setup_.period_ns = static_cast<std::int64_t>(p);
  }
  setup_.trigger = r.trigger_input;
  setup_.latency = Time::from_seconds(r.config->latency);
  setup_.async = r.config->latency > 0;
  setup_.policy = r.config->on_fault;

  stats_.name = setup_.name;
  stats_.type = r.config->type;
  for (const auto& in : r.type->spec.inputs())
    inputs_.push_back(std::make_unique<InputPortImpl>(in.name, *in.type, in.options));
  // Outputs are held until the step returns when the node is
  // asynchronous (they appear after its latency) or may keep running
  // after a fault (a step that faults half-way then publishes nothing).
  // Under the default policy, stop, a fault ends the run before anyone
  // reads them, so they go straight to the inputs: no cost.
  setup_.deferred = setup_.async || setup_.policy != FaultPolicy::kStop;
  for (const auto& out : r.type->spec.outputs()) {
    outputs_.push_back(std::make_unique<OutputPortImpl>(out.name, *out.type));
    outputs_.back()->set_deferred(setup_.deferred);
  }
  loop_.rejected_seen.assign(outputs_.size(), 0);
  if (realtime && setup_.async) {
    for (auto& in : inputs_) in->enable_locking();
    for (auto& out : outputs_) out->enable_locking();
  }
}

NodeRuntime::~NodeRuntime() = default;

void NodeRuntime::substitute(const std::string& key, ParamValue value) {
  setup_.substituted.emplace(key, std::move(value));
}

void NodeRuntime::add_node_fault(FaultRuntime* f, bool holds_outputs) {
  setup_.node_faults.push_back(f);
  if (holds_outputs && !setup_.deferred) {
    setup_.deferred = true;
    for (auto& out : outputs_) out->set_deferred(true);
  }
}

void NodeRuntime::attach(std::unique_ptr<NodeContext> ctx, const LogSink& log) {
  ctx_ = std::move(ctx);
  logger_ = std::make_unique<NodeLogger>(log, setup_.name, loop_.now);
}

Context* NodeRuntime::context() { return ctx_.get(); }

const ParamValue* NodeRuntime::param(std::string_view key) const {
  if (const auto s = setup_.substituted.find(key); s != setup_.substituted.end()) [[unlikely]]
    return &s->second;
  const auto it = setup_.res->params.find(key);
  return it == setup_.res->params.end() ? nullptr : &it->second;
}

void NodeRuntime::fold_step_timing(double hz) {
  if (timing_.steps)
    stats_.exec_seconds += static_cast<double>(timing_.cycles) / hz *
                           (static_cast<double>(stats_.steps) / static_cast<double>(timing_.steps));
  stats_.max_step_seconds =
      std::max(stats_.max_step_seconds, static_cast<double>(timing_.max_cycles) / hz);
}

}  // namespace amflow
