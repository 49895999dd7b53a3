#pragma once
// One node instance and everything the engine keeps about it (not
// installed). As in Drake, where a system is const and its state lives in a
// context the simulator owns, the runtime separates what building fixes
// (Setup: identity, schedule, fault policy, delivery mode) from what the
// step loop changes (the schedule's position, busy times, the fault policy's
// effect), from the statistics, and gives each party methods rather than
// fields:
//   engine.cpp, fault_injection.cpp  build it (the "building" methods)
//   sim_executor.cpp, realtime_executor.cpp, stepping.cpp  step it
//   node_context.cpp  the node's own view (parameters, ports, metrics)
//   run_record.cpp    reads its statistics at the end
// The realtime worker of an asynchronous node is the realtime executor's.

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "amflow/framework/age_histogram.hpp"
#include "amflow/framework/engine.hpp"
#include "amflow/framework/ports_impl.hpp"

#if defined(__x86_64__) || defined(__i386__)
#include <x86intrin.h>
#endif

namespace amflow {

class NodeContext;
class NodeLogger;
struct FaultRuntime;

// Step timing on every step of every node must cost little next to a
// trivial step: a cycle counter where there is one (a few ns; a VM's
// clock_gettime can cost 30+ ns), converted to seconds at the end.
inline std::uint64_t cycles() {
#if defined(__x86_64__) || defined(__i386__)
  return __rdtsc();
#else
  return static_cast<std::uint64_t>(std::chrono::steady_clock::now().time_since_epoch().count());
#endif
}

/// Realtime mode: the ages of one input's messages at its consumer.
struct AgeProbe {
  InputPortImpl* port = nullptr;
  std::uint64_t mark = 0;  ///< port->received() when last measured
  std::string producer;    ///< "node.output"
  AgeHistogram hist;
};

class NodeRuntime {
 public:
  /// What building the engine fixes; read-only once the run starts.
  struct Setup {
    const ResolvedNode* res = nullptr;
    std::size_t index = 0;  ///< in ResolvedGraph::nodes (and Engine::Impl::nodes)
    std::string name;
    bool periodic = false;
    double rate = 0.0;           ///< Hz; 0 if triggered
    std::int64_t period_ns = 0;  ///< exact period if 1e9 / rate is an integer, else 0
    int trigger = -1;            ///< the trigger input of a triggered node
    bool async = false;          ///< it has a latency: its outputs appear after it
    Time latency;
    FaultPolicy policy = FaultPolicy::kStop;
    bool deferred = false;                   ///< outputs held until the step returns
    std::vector<FaultRuntime*> node_faults;  ///< throw/overrun faults (usually none)
    /// String parameters with `${run_dir}` replaced (the others: res->params).
    std::map<std::string, ParamValue, std::less<>> substituted;
  };

  /// The runtime of node `r`, the graph's node `index` (schedule, policy,
  /// ports; no instance yet).
  NodeRuntime(const ResolvedNode& r, std::size_t index, std::uint64_t run_seed, bool realtime);
  ~NodeRuntime();
  NodeRuntime(const NodeRuntime&) = delete;
  NodeRuntime& operator=(const NodeRuntime&) = delete;

  // ---------------------------------------------------------- building
  /// Parameter `key` reads `value` instead of its resolved value.
  void substitute(const std::string& key, ParamValue value);
  /// A node fault of this node; an overrun holds the outputs (they appear late).
  void add_node_fault(FaultRuntime* f, bool holds_outputs);
  /// The node's context and logger (before set_node).
  void attach(std::unique_ptr<NodeContext> ctx, const LogSink& log);
  /// The instance its plugin's factory made.
  void set_node(std::unique_ptr<Node> node) { node_ = std::move(node); }
  void add_age_probe(AgeProbe p) { ages_.push_back(std::move(p)); }

  // ---------------------------------------------------------- what it is
  const Setup& setup() const { return setup_; }
  const std::string& name() const { return setup_.name; }
  std::size_t index() const { return setup_.index; }
  const ResolvedNode& resolved() const { return *setup_.res; }
  bool periodic() const { return setup_.periodic; }
  bool async() const { return setup_.async; }
  bool deferred() const { return setup_.deferred; }
  Time latency() const { return setup_.latency; }
  FaultPolicy policy() const { return setup_.policy; }
  bool has_node_faults() const { return !setup_.node_faults.empty(); }
  const std::vector<FaultRuntime*>& node_faults() const { return setup_.node_faults; }
  /// A parameter as the node reads it, or null if it has none of that name.
  const ParamValue* param(std::string_view key) const;

  Node& node() { return *node_; }
  Context* context();
  NodeLogger& log() { return *logger_; }
  Rng& rng() { return rng_; }
  std::size_t num_inputs() const { return inputs_.size(); }
  std::size_t num_outputs() const { return outputs_.size(); }
  InputPortImpl& input(std::size_t i) { return *inputs_[i]; }
  OutputPortImpl& output(std::size_t i) { return *outputs_[i]; }

  // ---------------------------------------------------------- the step loop
  /// The time of the step running, or of the last (Context::now).
  Time now() const { return loop_.now; }
  void set_now(Time t) { loop_.now = t; }
  bool disabled() const { return loop_.disabled; }
  /// No more steps; `record`: NodeStats says it was disabled (its policy
  /// disabled it, not a failed start()).
  void disable(bool record) {
    loop_.disabled = true;
    if (record) stats_.disabled = true;
  }
  /// A periodic node: its next activation time, whether it is due at `t`,
  /// and the step to the one after.
  Time next() const { return loop_.next; }
  bool due(Time t) const { return loop_.next == t; }
  void advance_schedule() {
    ++loop_.k;
    loop_.next = setup_.period_ns ? Time{loop_.next.ns + setup_.period_ns}
                                  : activation_time(loop_.k, setup_.rate);
  }
  /// A triggered node: its trigger input received since its last step.
  bool trigger_updated() const { return inputs_[setup_.trigger]->updated(); }
  /// Busy with a step (asynchronous, or an overrun fault) until busy_until.
  bool busy_at(Time t) const { return t < loop_.busy_until; }
  void set_busy_until(Time t) { loop_.busy_until = t; }

  /// Counts an activation of a busy node as an overrun: every one of a
  /// periodic node's, a triggered node's once per trigger message (its
  /// trigger stays pending, and is activated again each tick, until the
  /// node is free).
  void count_overrun() {
    if (setup_.periodic) {
      ++stats_.overruns;
      return;
    }
    const std::uint64_t received = inputs_[setup_.trigger]->received();
    if (received != loop_.overrun_seen) {
      loop_.overrun_seen = received;
      ++stats_.overruns;
    }
  }
  /// A busy node's activation is about to start a step: the trigger
  /// messages so far are that step's, none of them an overrun.
  void note_step_started() {
    if (!setup_.periodic) loop_.overrun_seen = inputs_[setup_.trigger]->received();
  }

  /// Runs one step at `t` on this thread, timing it (every step, or one in
  /// 16 for short steps). Returns false, with `error` set, if it threw.
  bool step(Time t, std::string& error);
  /// The same, then sleeps `sleep_s` more inside the timed part (a realtime
  /// overrun fault), if `sleep_s` > 0.
  bool step(Time t, std::string& error, double sleep_s);
  /// An injected throw replaced the step at `t`: counted as a step.
  void count_replaced_step(Time t) {
    loop_.now = t;  // the fault's log line carries the step's time
    ++stats_.steps;
  }
  /// A step of an asynchronous node that took `seconds` on its realtime
  /// worker (settled on the run's thread).
  void count_worker_step(double seconds) {
    ++stats_.steps;
    stats_.exec_seconds += seconds;
    stats_.max_step_seconds = std::max(stats_.max_step_seconds, seconds);
  }
  /// Whether output `i` refused a non-finite message since the last call.
  bool output_rejected(std::size_t i) {
    const std::uint64_t r = outputs_[i]->rejected();
    if (r == loop_.rejected_seen[i]) [[likely]]
      return false;
    loop_.rejected_seen[i] = r;
    return true;
  }
  /// The step has seen what its inputs received.
  void mark_inputs_seen() {
    for (auto& in : inputs_) in->mark_seen();
  }
  /// Delivers (or, after a faulted step, drops) the messages it held.
  void flush_outputs(bool deliver) {
    for (auto& out : outputs_) out->flush(deliver);  // a faulted step publishes nothing
  }

  /// Realtime mode: measures, at the start of a step, the age of every
  /// message its inputs received since its last step (`now_ns()`, the time
  /// since the run's start, is read once and only if there is one).
  bool measures_ages() const { return !ages_.empty(); }
  template <class Clock>
  void measure_ages(Clock&& now_ns) {
    std::int64_t now = INT64_MIN;
    for (AgeProbe& a : ages_) {
      const auto stamp = a.port->type().stamp;
      a.port->for_each_new(a.mark, [&](const void* m) {
        if (now == INT64_MIN) now = now_ns();
        a.hist.add(now - stamp(m).ns);
      });
    }
  }

  // ---------------------------------------------------------- statistics
  const NodeStats& stats() const { return stats_; }
  void count_fault() { ++stats_.faults; }
  void count_deadline_miss() { ++stats_.deadline_misses; }
  /// Converts the cycle counts of the timed steps into seconds (`hz`:
  /// cycles per second), at the end of the run.
  void fold_step_timing(double hz);
  void set_metric(std::string_view key, double value) { metrics_[std::string(key)] = value; }
  const std::map<std::string, double>& metrics() const { return metrics_; }
  const std::vector<AgeProbe>& ages() const { return ages_; }

 private:
  /// What the step loop changes.
  struct Loop {
    Time now;
    std::int64_t k = 0;  ///< periodic activations so far
    Time next;           ///< the next periodic activation
    Time busy_until;
    bool disabled = false;
    /// A triggered node's trigger messages up to its last counted overrun
    /// (count_overrun).
    std::uint64_t overrun_seen = 0;
    std::vector<std::uint64_t> rejected_seen;  ///< per output
  };
  /// Step timing (see step()): cycles summed over the timed steps.
  struct Timing {
    std::uint64_t cycles = 0, steps = 0, max_cycles = 0;
    bool every_step = false;
  };
  template <bool kOverrun>
  bool step_impl(Time t, std::string& error, double sleep_s);

  // Declared first so that it is destroyed last: the node's code lives in it.
  std::shared_ptr<LoadedPlugin> plugin_;
  Setup setup_;
  Loop loop_;
  Timing timing_;
  NodeStats stats_;
  std::map<std::string, double> metrics_;
  std::vector<std::unique_ptr<InputPortImpl>> inputs_;
  std::vector<std::unique_ptr<OutputPortImpl>> outputs_;
  Rng rng_;
  std::unique_ptr<NodeContext> ctx_;
  std::unique_ptr<NodeLogger> logger_;
  std::unique_ptr<Node> node_;  // destroyed before the plugin (declared after it)
  /// Realtime mode: the inputs whose message ages are measured (written by
  /// the thread that steps the node, read after the run).
  std::vector<AgeProbe> ages_;
};

}  // namespace amflow
