#pragma once
// Engine internals shared by the engine's source files (not installed):
//   node_runtime.hpp/.cpp  one node's runtime: setup, step-loop state, statistics
//   engine.cpp             build and wiring, run orchestration
//   node_context.cpp       the Context a node sees, and its logger
//   stepping.cpp           stepping code both executors share
//   sim_executor.cpp       the deterministic sim-time executor
//   realtime_executor.cpp  the wall-clock executor and its worker threads
//   run_record.cpp         step timing, metrics and NodeStats at the end

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "amflow/framework/engine.hpp"
#include "amflow/framework/ports_impl.hpp"
#include "node_runtime.hpp"

namespace amflow {

class FaultInjector;

// ------------------------------------------------------------ node_context.cpp

/// The engine's Context for one node.
class NodeContext final : public Context {
 public:
  NodeContext(Engine::Impl& eng, NodeRuntime& rt) : eng_(eng), rt_(rt) {}
  const std::string& node_name() const override;
  double rate() const override;
  const ParamValue& param_value(std::string_view name) const override;
  InputPort& input_port(std::string_view name, const MessageType& type) override;
  OutputPort& output_port(std::string_view name, const MessageType& type) override;
  Time now() const override;
  Logger& log() override;
  Rng& rng() override;
  std::uint64_t seed() const override;
  void set_metric(std::string_view key, double value) override;
  std::string resolve_path(std::string_view param_name) const override;
  void end_run(std::string_view reason) override;

 private:
  Engine::Impl& eng_;
  NodeRuntime& rt_;
};

/// A node's log: "[time] [node] level: text" to the run's log sink, and to
/// the terminal from the sink's level up.
class NodeLogger final : public Logger {
 public:
  NodeLogger(const LogSink& sink, const std::string& name, const Time& now)
      : sink_(sink), name_(name), now_(now) {}
  void write(LogLevel level, std::string_view text) override;
  LogLevel level() const override { return LogLevel::kDebug; }

 private:
  const LogSink& sink_;
  const std::string& name_;
  const Time& now_;
  static inline std::mutex mutex_;
};

// ------------------------------------------------------------ fault_injection.cpp

/// The run-time state of one enabled fault: its random streams (derived
/// from the run seed and the fault's name), what it has done, its events.
struct FaultRuntime {
  const ResolvedFault* res = nullptr;
  const FaultConfig* cfg = nullptr;
  std::string target;  ///< "node.port" or "node", for events
  // Two streams, so that which messages a fault hits does not depend on
  // what it does to them: "faults.<name>.decisions" draws one number per
  // message (or step) in the window when it has a rate; "faults.<name>.values"
  // draws the noise, spikes and surviving points.
  Rng rng;
  Rng value_rng;
  std::uint64_t applied = 0;
  bool begun = false, ended = false;  // window edges of a continuous fault
  // At most kEventsPerSecond events per sim second; the rest are counted.
  std::int64_t event_second = -1;
  std::uint64_t events_this_second = 0, suppressed = 0;

  /// Whether the fault acts on the message or step at `now` (main thread):
  /// in its window, and drawn with probability `rate` if it has one.
  bool decide(Engine::Impl& e, Time now);
  /// Reports one event (or counts it, past the per-second cap).
  void event(Engine::Impl& e, Time t, const std::string& action);
  /// At the end of the run: the pending summary and window end.
  void finish(Engine::Impl& e, Time end);
};

/// What the node faults of a node do to one step.
struct StepFault {
  bool thrown = false;
  std::string error;     ///< the step's error if thrown
  double overrun = 0.0;  ///< s the step is longer
};

/// An edge fault spliced between an output and the inputs it acts on (like
/// the recorder's taps): decides per message, then forwards it, a changed
/// copy, nothing, or queues it for later.
class FaultInjector final : public InputPortImpl {
 public:
  FaultInjector(Engine::Impl& e, FaultRuntime& f, const MessageType& type,
                std::vector<InputPortImpl*> next);
  void deliver(std::shared_ptr<const void>&& msg) override;
  /// Delivers to the next hops (inputs, or the next injector).
  void forward(const std::shared_ptr<const void>& msg) {
    for (InputPortImpl* n : next_) n->deliver(msg);
  }

 private:
  Engine::Impl& e_;
  FaultRuntime& f_;
  std::vector<InputPortImpl*> next_;
  std::shared_ptr<const void> last_good_;  // freeze: the last message passed unchanged
  Time queued_until_;                      // delay: due time of the last queued message
};

/// A message an injector delays, due at `due`.
struct DelayedDelivery {
  Time due;
  std::uint64_t seq;  ///< order among deliveries due at the same time
  FaultInjector* via;
  std::shared_ptr<const void> msg;
};

// ------------------------------------------------------------ the run's state

struct Engine::Impl {
  const ResolvedGraph& graph;
  EngineOptions opts;
  std::vector<std::unique_ptr<NodeRuntime>> nodes;  // graph order
  std::vector<NodeRuntime*> order;                  // execution order
  std::vector<NodeRuntime*> triggered;              // triggered nodes, execution order
  bool realtime = false;
  bool stop = false;
  // Context::end_run: set by any node (async ones from their worker thread).
  std::atomic<bool> end_requested{false};
  std::mutex end_mutex;
  std::string end_reason;
  RunResult result;
  Time end;
  std::chrono::steady_clock::time_point wall_start;
  std::chrono::steady_clock::time_point next_checkpoint;

  // Faults (none in most runs: then none of this is touched).
  std::vector<std::unique_ptr<FaultRuntime>> faults;
  std::vector<std::unique_ptr<FaultInjector>> injectors;
  std::vector<DelayedDelivery> delayed;  // sorted by (due, seq)
  std::uint64_t delayed_seq = 0;

  Impl(const ResolvedGraph& g, EngineOptions o) : graph(g), opts(std::move(o)) {}

  // fault_injection.cpp
  /// Creates the faults' state, marks the nodes with node faults, and
  /// splices injectors into `entry` (the input each edge delivers to).
  void build_faults(std::vector<InputPortImpl*>& entry);
  /// Queues a delayed message; delivers those due by `t`.
  void schedule_delivery(Time due, FaultInjector* via, std::shared_ptr<const void> msg);
  void deliver_delayed(Time t);
  Time next_delayed() const { return delayed.empty() ? Time{INT64_MAX} : delayed.front().due; }
  /// Decides the node faults of `rt` for its step at `t` (main thread).
  StepFault decide_node_faults(NodeRuntime& rt, Time t);
  /// Window ends and summaries at the end of the run; the faults' metrics.
  void finish_faults();

  // engine.cpp
  void build();
  void create_node(NodeRuntime& rt, std::vector<Diagnostic>& diags) const;
  void wire();
  void configure_node(NodeRuntime& rt, std::vector<Diagnostic>& diags);
  /// `${run_dir}` in the node's string parameters (node_context.cpp).
  void substitute_run_dir(NodeRuntime& rt, std::vector<Diagnostic>& diags) const;
  void start_nodes();
  void stop_nodes();
  void build_age_probes();
};

// ------------------------------------------------------------ stepping.cpp

/// Records a fault of `rt` at `t` and applies its policy (stop the run, hold
/// its last outputs, or disable it).
void fault(Engine::Impl& e, NodeRuntime& rt, Time t, const std::string& what);

/// After a step: the fault it raised (`error`, or null), the non-finite
/// messages its outputs refused, its inputs marked seen. Returns whether
/// the step's held outputs may be delivered.
bool settle_step(Engine::Impl& e, NodeRuntime& rt, Time t, const std::string* error);

/// The earliest activation time of the periodic nodes.
Time first_activation(const Engine::Impl& e);

/// Polls opts.interrupted every 256 ticks; true (status set) if it fired.
/// Every 16 ticks it also looks at the wall clock and calls opts.checkpoint
/// when a checkpoint period has passed.
bool interrupted(Engine::Impl& e, std::uint64_t tick, Time t);

/// Calls opts.progress every ~0.5% of the run.
class ProgressReport {
 public:
  explicit ProgressReport(const Engine::Impl& e)
      : step_{std::max<std::int64_t>(1, e.end.ns / 200)} {}
  void at(const Engine::Impl& e, Time t) {
    if (e.opts.progress && t >= next_) {
      e.opts.progress(t, e.end);
      next_ = t + step_;
    }
  }

 private:
  Time step_;
  Time next_;
};

/// True (result set) if a node asked to end the run (Context::end_run).
bool end_requested_at(Engine::Impl& e, Time t);

/// One tick at `t`: runs the periodic nodes due now and the triggered nodes
/// whose trigger input received, in execution order, then the triggered
/// nodes fed by nodes later in the order (through non-feedthrough inputs)
/// until quiet. `x` is the executor: x.activate(rt, t) runs a node,
/// x.after_periodic(rt) follows a periodic activation once the node's next
/// activation time is set. Returns the next activation time.
template <class Executor>
Time run_tick(Engine::Impl& e, Time t, Executor& x) {
  Time next{INT64_MAX};
  for (NodeRuntime* rt : e.order) {
    if (rt->disabled() || e.stop) continue;
    if (rt->periodic()) {
      if (rt->due(t)) {
        x.activate(*rt, t);
        rt->advance_schedule();
        x.after_periodic(*rt);
      }
      if (!rt->disabled()) next = std::min(next, rt->next());
    } else if (rt->trigger_updated()) {
      x.activate(*rt, t);
    }
  }
  for (std::size_t pass = 0; pass < e.triggered.size() && !e.stop; ++pass) {
    bool any = false;
    for (NodeRuntime* rt : e.triggered) {
      if (!rt->disabled() && rt->trigger_updated()) {
        x.activate(*rt, t);
        any = true;
      }
    }
    if (!any) break;
  }
  return next;
}

// ------------------------------------------------------------ executors

/// sim_executor.cpp: runs the graph in sim time, as fast as it goes.
void run_sim(Engine::Impl& e);

/// realtime_executor.cpp: runs the graph against the wall clock, each
/// asynchronous node on a worker thread of its own (the executor's: joined
/// when it returns or throws).
void run_realtime(Engine::Impl& e);

// ------------------------------------------------------------ run_record.cpp

/// Converts the cycle counts of the timed steps into NodeStats seconds.
void fold_step_timing(Engine::Impl& e, std::uint64_t cycles_start);

/// The run's metrics (the nodes' own, then engine.*) and per-node stats.
void assemble_run_record(Engine::Impl& e);

/// The run so far, for EngineOptions::checkpoint (see there).
RunResult snapshot_run_record(const Engine::Impl& e);

}  // namespace amflow
