// What a run leaves: step timing in seconds, the metrics (the nodes' own,
// then the engine's) and the per-node statistics.
#include "engine_internal.hpp"

namespace amflow {

const char* to_string(RunStatus s) {
  switch (s) {
    case RunStatus::kCompleted:
      return "completed";
    case RunStatus::kFaulted:
      return "faulted";
    case RunStatus::kInterrupted:
      return "interrupted";
  }
  return "?";
}

namespace {

/// Cycles per second: measured over the run when it lasted long enough,
/// else from a one-off 2 ms calibration per process.
double cycles_per_second(std::chrono::steady_clock::time_point w0, std::uint64_t c0) {
  const auto w1 = std::chrono::steady_clock::now();
  const std::uint64_t c1 = cycles();
  if (w1 - w0 >= std::chrono::milliseconds(20))
    return static_cast<double>(c1 - c0) / std::chrono::duration<double>(w1 - w0).count();
  static const double calibrated = [] {
    const auto a = std::chrono::steady_clock::now();
    const std::uint64_t ca = cycles();
    auto b = a;
    while (b - a < std::chrono::milliseconds(2)) b = std::chrono::steady_clock::now();
    return static_cast<double>(cycles() - ca) / std::chrono::duration<double>(b - a).count();
  }();
  return calibrated;
}

/// Moves one node's own metrics into the result; a key already set by
/// another node is a conflict, and the first node keeps it.
void collect_node_metrics(Engine::Impl& e, const NodeRuntime& rt,
                          std::map<std::string, std::string>& owner) {
  for (const auto& [k, v] : rt.metrics()) {
    if (const auto it = owner.find(k); it != owner.end()) {
      e.result.metric_conflicts.push_back("metric '" + k + "' set by both '" + it->second +
                                          "' and '" + rt.name() + "'");
      continue;
    }
    owner[k] = rt.name();
    e.result.metrics[k] = v;
  }
}

/// The engine's per-node metrics and the node's NodeStats.
void collect_node_stats(Engine::Impl& e, const NodeRuntime& rt) {
  const NodeStats& s = rt.stats();
  if (s.faults) e.result.metrics["engine.faults." + rt.name()] = static_cast<double>(s.faults);
  if (s.overruns)
    e.result.metrics["engine.overruns." + rt.name()] = static_cast<double>(s.overruns);
  if (e.realtime)
    e.result.metrics["engine.deadline_misses." + rt.name()] =
        static_cast<double>(s.deadline_misses);
  e.result.nodes.push_back(s);
}

/// Realtime mode: the ages of one node's inputs, into the result and the
/// metrics engine.age.<node>.<input>.* (only .count when none was measured).
void collect_node_ages(Engine::Impl& e, const NodeRuntime& rt) {
  for (const AgeProbe& a : rt.ages()) {
    const AgeHistogram& h = a.hist;
    InputAgeStats s;
    s.node = rt.name();
    s.input = a.port->name();
    s.producer = a.producer;
    s.count = h.count();
    s.negative = h.negative();
    s.mean_ms = h.mean_seconds() * 1e3;
    s.p50_ms = h.quantile_seconds(0.50) * 1e3;
    s.p90_ms = h.quantile_seconds(0.90) * 1e3;
    s.p99_ms = h.quantile_seconds(0.99) * 1e3;
    s.max_ms = h.max_seconds() * 1e3;
    const std::string key = "engine.age." + s.node + "." + s.input + ".";
    auto& m = e.result.metrics;
    m[key + "count"] = static_cast<double>(s.count);
    if (s.count) {
      m[key + "mean_ms"] = s.mean_ms;
      m[key + "p50_ms"] = s.p50_ms;
      m[key + "p90_ms"] = s.p90_ms;
      m[key + "p99_ms"] = s.p99_ms;
      m[key + "max_ms"] = s.max_ms;
    }
    if (s.negative) m[key + "negative"] = static_cast<double>(s.negative);
    e.result.ages.push_back(std::move(s));
  }
}

}  // namespace

void fold_step_timing(Engine::Impl& e, std::uint64_t cycles_start) {
  const double hz = cycles_per_second(e.wall_start, cycles_start);
  for (auto& rt : e.nodes) rt->fold_step_timing(hz);
}

void assemble_run_record(Engine::Impl& e) {
  std::map<std::string, std::string> owner;
  std::uint64_t faults = 0;
  for (const auto& rt : e.nodes) {
    collect_node_metrics(e, *rt, owner);
    faults += rt->stats().faults;
    collect_node_stats(e, *rt);
    if (e.realtime) collect_node_ages(e, *rt);
  }
  e.result.metrics["engine.faults"] = static_cast<double>(faults);
  e.result.metrics["engine.sim_time"] = e.result.sim_time.seconds();
  e.result.metrics["engine.ended_early"] = e.result.ended_early ? 1.0 : 0.0;
}

RunResult snapshot_run_record(const Engine::Impl& e) {
  RunResult r;
  r.status = e.result.status;
  r.message = e.result.message;
  r.sim_time = e.result.sim_time;
  r.wall_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - e.wall_start).count();
  std::uint64_t faults = 0;
  for (const auto& rt : e.nodes) {
    // An asynchronous node's step runs on a worker in realtime mode and may
    // be setting a metric right now: its metrics wait for the end. Its
    // statistics are the run's thread's (the worker's step time is counted
    // when the step is settled).
    if (!(e.realtime && rt->async()))
      for (const auto& [k, v] : rt->metrics()) r.metrics.emplace(k, v);
    NodeStats s = rt->stats();
    faults += s.faults;
    s.exec_seconds = 0.0;  // folded from cycle counts at the end only
    s.max_step_seconds = 0.0;
    if (s.faults) r.metrics["engine.faults." + rt->name()] = static_cast<double>(s.faults);
    r.nodes.push_back(std::move(s));
  }
  r.metrics["engine.faults"] = static_cast<double>(faults);
  r.metrics["engine.sim_time"] = r.sim_time.seconds();
  return r;
}

}  // namespace amflow
