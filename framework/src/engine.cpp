#include "amflow/framework/engine.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <sstream>
#include <thread>

#include "amflow/framework/ports_impl.hpp"
#include "amflow/framework/recorder.hpp"

#if defined(__x86_64__) || defined(__i386__)
#include <x86intrin.h>
#endif

namespace fs = std::filesystem;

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

const char* level_name(LogLevel l) {
  switch (l) {
    case LogLevel::kDebug:
      return "debug";
    case LogLevel::kInfo:
      return "info";
    case LogLevel::kWarn:
      return "warn";
    case LogLevel::kError:
      return "error";
  }
  return "?";
}

std::string format_time(Time t) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%10.4f", t.seconds());
  return buf;
}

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

}  // namespace

struct NodeRuntime;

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

class NodeLogger final : public Logger {
 public:
  NodeLogger(const LogSink& sink, const std::string& name, const Time& now)
      : sink_(sink), name_(name), now_(now) {}
  void write(LogLevel level, std::string_view text) override {
    std::string line = "[" + format_time(now_) + "] [" + name_ + "] " + level_name(level) + ": ";
    line += text;
    std::lock_guard lock(mutex_);
    if (sink_.write) sink_.write(line);
    if (level >= sink_.terminal_level) std::fprintf(stderr, "%s\n", line.c_str());
  }
  LogLevel level() const override { return LogLevel::kDebug; }

 private:
  const LogSink& sink_;
  const std::string& name_;
  const Time& now_;
  static inline std::mutex mutex_;
};

struct NodeRuntime {
  // Declared first so that it is destroyed last: the node's code lives in it.
  std::shared_ptr<LoadedPlugin> plugin;
  const ResolvedNode* res = nullptr;
  std::string name;
  std::vector<std::unique_ptr<InputPortImpl>> inputs;
  std::vector<std::unique_ptr<OutputPortImpl>> outputs;
  std::vector<std::uint64_t> rejected_seen;
  Time now;
  std::unique_ptr<NodeContext> ctx;
  std::unique_ptr<NodeLogger> logger;
  Rng rng;
  std::map<std::string, double> metrics;
  bool periodic = false;
  double rate = 0.0;
  std::int64_t period_ns = 0;  ///< exact period if 1e9 / rate is an integer, else 0
  std::int64_t k = 0;
  Time next;
  int trigger = -1;
  bool async = false;
  Time latency;
  Time busy_until;
  FaultPolicy policy = FaultPolicy::kStop;
  bool deferred = false;  ///< outputs held until the step returns
  bool disabled = false;
  NodeStats stats;
  // Step timing (see run_node): cycles summed over the timed steps.
  std::uint64_t timed_cycles = 0, timed_steps = 0, max_cycles = 0;
  bool time_every_step = false;
  std::unique_ptr<Node> node;  // destroyed before the plugin (declared after it)

  // Realtime worker of an asynchronous node.
  std::thread worker;
  std::mutex m;
  std::condition_variable cv;
  bool job = false, job_done = false, quit = false;
  Time job_time;
  std::string job_error;
};

struct Release {
  Time t;
  std::uint64_t seq;
  OutputPortImpl* out;
  std::shared_ptr<const void> msg;
};

struct Engine::Impl {
  const ResolvedGraph& graph;
  EngineOptions opts;
  std::vector<std::unique_ptr<NodeRuntime>> nodes;  // graph order
  std::vector<NodeRuntime*> order;                  // execution order
  std::vector<NodeRuntime*> triggered;              // triggered nodes, execution order
  std::vector<Release> releases;                    // sorted by (t, seq)
  std::uint64_t release_seq = 0;
  std::vector<std::shared_ptr<const void>> scratch;
  bool realtime = false;
  bool stop = false;
  // Context::end_run: set by any node (async ones from their worker thread).
  std::atomic<bool> end_requested{false};
  std::mutex end_mutex;
  std::string end_reason;
  RunResult result;
  Time end;
  std::chrono::steady_clock::time_point wall_start;

  Impl(const ResolvedGraph& g, EngineOptions o) : graph(g), opts(std::move(o)) {}

  void build();
  void run_node(NodeRuntime& rt, Time t);
  void finish_step(NodeRuntime& rt, Time t, const std::string* error);
  void fault(NodeRuntime& rt, Time t, const std::string& what);
  void release_due(Time t);
  void run_loop();
  void start_worker(NodeRuntime& rt);
  void poll_workers();
  void stop_workers();
};

// ------------------------------------------------------------ context

const std::string& NodeContext::node_name() const { return rt_.name; }
void NodeContext::end_run(std::string_view reason) {
  std::lock_guard lock(eng_.end_mutex);
  if (eng_.end_requested.load()) return;
  eng_.end_reason = rt_.name + ": " + std::string(reason);
  eng_.end_requested.store(true);
}
double NodeContext::rate() const { return rt_.rate; }
const ParamValue& NodeContext::param_value(std::string_view name) const {
  const auto it = rt_.res->params.find(name);
  if (it == rt_.res->params.end())
    throw ConfigError(std::string(name), "node type '" + rt_.res->config->type +
                                             "' reads parameter '" + std::string(name) +
                                             "' that its describe() does not declare");
  return it->second;
}
InputPort& NodeContext::input_port(std::string_view name, const MessageType& type) {
  for (auto& in : rt_.inputs) {
    if (in->name() == name) {
      if (in->type().name != type.name)
        throw ConfigError("", "input '" + std::string(name) + "' is declared as " +
                                  std::string(in->type().name) + " but bound as " +
                                  std::string(type.name));
      return *in;
    }
  }
  throw ConfigError("", "input '" + std::string(name) + "' is not declared by node type '" +
                            rt_.res->config->type + "'");
}
OutputPort& NodeContext::output_port(std::string_view name, const MessageType& type) {
  for (auto& out : rt_.outputs) {
    if (out->name() == name) {
      if (out->type().name != type.name)
        throw ConfigError("", "output '" + std::string(name) + "' is declared as " +
                                  std::string(out->type().name) + " but bound as " +
                                  std::string(type.name));
      return *out;
    }
  }
  throw ConfigError("", "output '" + std::string(name) + "' is not declared by node type '" +
                            rt_.res->config->type + "'");
}
Time NodeContext::now() const { return rt_.now; }
Logger& NodeContext::log() { return *rt_.logger; }
Rng& NodeContext::rng() { return rt_.rng; }
std::uint64_t NodeContext::seed() const { return eng_.graph.pipeline->clock.seed; }
void NodeContext::set_metric(std::string_view key, double value) {
  rt_.metrics[std::string(key)] = value;
}

std::string NodeContext::resolve_path(std::string_view param_name) const {
  const auto& v = param_value(param_name);
  const auto* s = std::get_if<std::string>(&v);
  if (!s)
    throw ConfigError(std::string(param_name),
                      "parameter '" + std::string(param_name) + "' is not a path");
  const fs::path p = *s;
  if (p.empty() || p.is_absolute()) return p.string();
  std::vector<fs::path> candidates;
  const auto lit = rt_.res->param_locs.find(param_name);
  if (lit != rt_.res->param_locs.end() && lit->second.file &&
      lit->second.file->rfind("--set", 0) != 0)
    candidates.push_back(fs::path(*lit->second.file).parent_path() / p);
  else
    candidates.push_back(fs::current_path() / p);
  if (const char* env = std::getenv("AMFLOW_DATA_PATH")) {
    std::stringstream ss(env);
    std::string part;
    while (std::getline(ss, part, ':'))
      if (!part.empty()) candidates.push_back(fs::path(part) / p);
  }
#ifdef AMFLOW_SOURCE_DIR
  candidates.push_back(fs::path(AMFLOW_SOURCE_DIR) / p);
#endif
  candidates.push_back(rt_.plugin->path.parent_path().parent_path().parent_path().parent_path() /
                       "share" / "amflow" / p);
  for (const auto& c : candidates)
    if (fs::exists(c)) return c.lexically_normal().string();
  return candidates.front().lexically_normal().string();
}

// ------------------------------------------------------------ build

void Engine::Impl::build() {
  const auto& cfg = *graph.pipeline;
  realtime = cfg.clock.mode == ClockMode::kRealtime;
  end = Time::from_seconds(cfg.clock.duration);
  scratch.reserve(64);
  releases.reserve(64);
  std::vector<Diagnostic> diags;
  for (const auto& r : graph.nodes) {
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
    rt->ctx = std::make_unique<NodeContext>(*this, *rt);
    rt->logger = std::make_unique<NodeLogger>(opts.log, rt->name, rt->now);
    const std::string where = "node '" + rt->name + "' (type '" + r.config->type +
                              "' from plugin '" + r.type->plugin->name + "')";
    try {
      rt->node.reset(r.type->info->create());
      if (!rt->node) throw std::runtime_error("the factory returned null");
    } catch (const std::exception& e) {
      diags.push_back(
          {r.config->loc, "nodes." + rt->name, where + ": constructor threw: " + e.what()});
    } catch (...) {
      diags.push_back({r.config->loc, "nodes." + rt->name,
                       where + ": constructor threw a non-standard exception"});
    }
    nodes.push_back(std::move(rt));
  }
  if (!diags.empty()) throw ConfigurationError(diags);

  for (const auto& e : graph.edges)
    nodes[e.from_node]->outputs[e.from_port]->connect(nodes[e.to_node]->inputs[e.to_port].get());
  for (const auto& e : graph.edges) nodes[e.to_node]->inputs[e.to_port]->set_connected(true);
  if (opts.recorder)
    for (const auto& rec : graph.record) {
      auto& out = *nodes[rec.node]->outputs[rec.port];
      out.connect(&opts.recorder->add(rec.topic, out.type()));
    }

  for (auto& rt : nodes) {
    rt->node->attach(rt->ctx.get());
    const auto& r = *rt->res;
    try {
      rt->node->configure();
    } catch (const ConfigError& e) {
      const auto lit = r.param_locs.find(e.key());
      const Loc loc = lit != r.param_locs.end() ? lit->second : r.config->loc;
      diags.push_back({loc, "nodes." + rt->name + (e.key().empty() ? "" : ".params." + e.key()),
                       "configure failed: " + std::string(e.what())});
    } catch (const std::exception& e) {
      diags.push_back(
          {r.config->loc, "nodes." + rt->name, "configure failed: " + std::string(e.what())});
    } catch (...) {
      diags.push_back(
          {r.config->loc, "nodes." + rt->name, "configure threw a non-standard exception"});
    }
  }
  if (!diags.empty()) throw ConfigurationError(diags);
  for (int i : graph.order) {
    order.push_back(nodes[i].get());
    if (!nodes[i]->periodic) triggered.push_back(nodes[i].get());
  }
}

// ------------------------------------------------------------ stepping

void Engine::Impl::fault(NodeRuntime& rt, Time t, const std::string& what) {
  ++rt.stats.faults;
  rt.logger->write(LogLevel::kError,
                   "fault (policy " + std::string(to_string(rt.policy)) + "): " + what);
  switch (rt.policy) {
    case FaultPolicy::kStop:
      if (!stop) {
        stop = true;
        result.status = RunStatus::kFaulted;
        result.message = "node '" + rt.name + "' (" + rt.res->config->type +
                         ") failed at t = " + std::to_string(t.seconds()) + " s: " + what;
      }
      break;
    case FaultPolicy::kHoldLast:
      break;
    case FaultPolicy::kDisable:
      rt.disabled = true;
      rt.stats.disabled = true;
      break;
  }
}

void Engine::Impl::finish_step(NodeRuntime& rt, Time t, const std::string* error) {
  bool ok = error == nullptr;
  if (!ok) fault(rt, t, *error);
  for (std::size_t i = 0; i < rt.outputs.size(); ++i) {
    auto& out = *rt.outputs[i];
    if (out.rejected() == rt.rejected_seen[i]) [[likely]]
      continue;
    rt.rejected_seen[i] = out.rejected();
    if (ok)
      fault(rt, t,
            "published a non-finite value on output '" + out.name() + "' (" +
                std::string(out.type().name) + ", field '" + std::string(out.rejected_field()) +
                "' component " + std::to_string(out.rejected_index()) +
                "); the message was not delivered");
    ok = false;
  }
  for (auto& in : rt.inputs) in->mark_seen();
  if (!rt.deferred) return;
  if (!(rt.async && !realtime)) {
    for (auto& out : rt.outputs) out->flush(ok);  // a faulted step publishes nothing
    return;
  }
  // Modelled latency: the outputs appear `latency` after the step's time.
  for (auto& out : rt.outputs) {
    scratch.clear();
    out->take_pending(scratch);
    if (!ok) continue;
    for (auto& m : scratch) {
      Release r{t + rt.latency, release_seq++, out.get(), std::move(m)};
      const auto pos = std::upper_bound(releases.begin(), releases.end(), r,
                                        [](const Release& a, const Release& b) {
                                          return a.t != b.t ? a.t < b.t : a.seq < b.seq;
                                        });
      releases.insert(pos, std::move(r));
    }
  }
  scratch.clear();
}

void Engine::Impl::run_node(NodeRuntime& rt, Time t) {
  if (rt.async) {
    if (t < rt.busy_until || (realtime && rt.job)) {
      ++rt.stats.overruns;
      return;
    }
    rt.busy_until = t + rt.latency;
    if (realtime) {
      {
        std::lock_guard lock(rt.m);
        rt.job = true;
        rt.job_done = false;
        rt.job_time = t;
      }
      rt.cv.notify_one();
      return;
    }
  }
  rt.now = t;
  // Reading the cycle counter costs ~17 ns in a VM: more than a trivial
  // node's step. Nodes time every step when their steps are long (the
  // first 16 decide: mean above ~1 us) or in realtime mode, else one step
  // in 16; exec time is extrapolated, the max is over the timed steps.
  const bool timed = rt.time_every_step || (rt.stats.steps & 15u) == 0;
  const std::uint64_t c0 = timed ? cycles() : 0;
  try {
    rt.node->step(t);
  } catch (const std::exception& e) {
    const std::string error = std::string("step threw: ") + e.what();
    finish_step(rt, t, &error);
    ++rt.stats.steps;
    return;
  } catch (...) {
    const std::string error = "step threw a non-standard exception";
    finish_step(rt, t, &error);
    ++rt.stats.steps;
    return;
  }
  if (timed) {
    const std::uint64_t dc = cycles() - c0;
    rt.timed_cycles += dc;
    ++rt.timed_steps;
    rt.max_cycles = std::max(rt.max_cycles, dc);
    if (rt.timed_steps == 2 && !rt.time_every_step)
      rt.time_every_step = rt.timed_cycles / rt.timed_steps > 3000;  // ~1 us at 3 GHz
  }
  ++rt.stats.steps;
  finish_step(rt, t, nullptr);
}

void Engine::Impl::start_worker(NodeRuntime& rt) {
  rt.worker = std::thread([this, &rt] {
    std::unique_lock lock(rt.m);
    while (true) {
      rt.cv.wait(lock, [&] { return rt.quit || (rt.job && !rt.job_done); });
      if (rt.quit) return;
      const Time t = rt.job_time;
      lock.unlock();
      rt.now = t;
      std::string error;
      const auto w0 = std::chrono::steady_clock::now();
      try {
        rt.node->step(t);
      } catch (const std::exception& e) {
        error = std::string("step threw: ") + e.what();
      } catch (...) {
        error = "step threw a non-standard exception";
      }
      const double dt =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
      lock.lock();
      rt.stats.exec_seconds += dt;
      rt.stats.max_step_seconds = std::max(rt.stats.max_step_seconds, dt);
      rt.job_error = error;
      rt.job_done = true;
    }
  });
}

void Engine::Impl::poll_workers() {
  for (auto& p : nodes) {
    NodeRuntime& rt = *p;
    if (!rt.async || !rt.worker.joinable()) continue;
    std::unique_lock lock(rt.m);
    if (!rt.job || !rt.job_done) continue;
    rt.job = false;
    const std::string error = rt.job_error;
    const Time t = rt.job_time;
    lock.unlock();
    ++rt.stats.steps;
    finish_step(rt, t, error.empty() ? nullptr : &error);
  }
}

void Engine::Impl::stop_workers() {
  for (auto& p : nodes) {
    if (!p->worker.joinable()) continue;
    {
      std::lock_guard lock(p->m);
      p->quit = true;
    }
    p->cv.notify_one();
    p->worker.join();
  }
}

void Engine::Impl::release_due(Time t) {
  std::size_t n = 0;
  while (n < releases.size() && releases[n].t <= t) {
    releases[n].out->deliver_now(releases[n].msg);
    ++n;
  }
  if (n) releases.erase(releases.begin(), releases.begin() + static_cast<std::ptrdiff_t>(n));
}

void Engine::Impl::run_loop() {
  const Time progress_step{std::max<std::int64_t>(1, end.ns / 200)};
  Time next_progress;
  using clock = std::chrono::steady_clock;
  Time t{INT64_MAX};
  for (NodeRuntime* rt : order)
    if (rt->periodic) t = std::min(t, rt->next);
  for (std::uint64_t tick = 0; !stop; ++tick) {
    if (!releases.empty()) t = std::min(t, releases.front().t);
    if (t >= end) break;
    if ((tick & 255u) == 0 && opts.interrupted && opts.interrupted()) {
      result.status = RunStatus::kInterrupted;
      result.message = "interrupted at t = " + std::to_string(t.seconds()) + " s";
      break;
    }
    if (realtime) {
      std::this_thread::sleep_until(wall_start + std::chrono::nanoseconds(t.ns));
      poll_workers();
    }
    result.sim_time = t;
    release_due(t);
    // One pass runs the nodes due now and finds the next activation time.
    Time next{INT64_MAX};
    for (NodeRuntime* rt : order) {
      if (rt->disabled || stop) continue;
      if (rt->periodic) {
        if (rt->next == t) {
          run_node(*rt, t);
          ++rt->k;
          rt->next =
              rt->period_ns ? Time{rt->next.ns + rt->period_ns} : activation_time(rt->k, rt->rate);
          if (realtime && !rt->async &&
              clock::now() > wall_start + std::chrono::nanoseconds(rt->next.ns))
            ++rt->stats.deadline_misses;
        }
        if (!rt->disabled) next = std::min(next, rt->next);
      } else if (rt->inputs[rt->trigger]->updated()) {
        run_node(*rt, t);
      }
    }
    // Triggered nodes fed by nodes later in the order (through
    // non-feedthrough inputs) run in the same tick, until quiet.
    for (std::size_t pass = 0; pass < triggered.size() && !stop; ++pass) {
      bool any = false;
      for (NodeRuntime* rt : triggered) {
        if (!rt->disabled && rt->inputs[rt->trigger]->updated()) {
          run_node(*rt, t);
          any = true;
        }
      }
      if (!any) break;
    }
    if (opts.progress && t >= next_progress) {
      opts.progress(t, end);
      next_progress = t + progress_step;
    }
    if (end_requested.load() && !stop) {
      std::lock_guard lock(end_mutex);
      char when[32];
      std::snprintf(when, sizeof when, "%.3f", t.seconds());
      result.message = std::string("ended at t = ") + when + " s by " + end_reason;
      result.ended_early = true;
      return;
    }
    t = next;
  }
  if (result.status == RunStatus::kCompleted) result.sim_time = end;
}

// ------------------------------------------------------------ engine

Engine::Engine(const ResolvedGraph& graph, EngineOptions opts)
    : impl_(std::make_unique<Impl>(graph, std::move(opts))) {
  impl_->build();
}

Engine::~Engine() {
  if (impl_) impl_->stop_workers();
}

RunResult Engine::run() {
  Impl& e = *impl_;
  for (auto& rt : e.nodes) {
    try {
      rt->node->start();
    } catch (const std::exception& ex) {
      e.fault(*rt, Time{}, std::string("start threw: ") + ex.what());
      if (rt->policy != FaultPolicy::kStop) rt->disabled = true;
    }
  }
  e.wall_start = std::chrono::steady_clock::now();
  const std::uint64_t cycles_start = cycles();
  if (e.realtime)
    for (auto& rt : e.nodes)
      if (rt->async) e.start_worker(*rt);
  if (!e.stop) e.run_loop();
  e.stop_workers();
  if (e.realtime) e.poll_workers();
  e.result.wall_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - e.wall_start).count();
  const double hz = cycles_per_second(e.wall_start, cycles_start);
  for (auto& rt : e.nodes) {
    if (rt->timed_steps)
      rt->stats.exec_seconds +=
          static_cast<double>(rt->timed_cycles) / hz *
          (static_cast<double>(rt->stats.steps) / static_cast<double>(rt->timed_steps));
    rt->stats.max_step_seconds =
        std::max(rt->stats.max_step_seconds, static_cast<double>(rt->max_cycles) / hz);
  }
  for (auto& rt : e.nodes) {
    rt->now = e.result.sim_time;
    try {
      rt->node->stop();
    } catch (const std::exception& ex) {
      rt->logger->write(LogLevel::kError, std::string("stop threw: ") + ex.what());
    }
  }
  if (e.opts.progress) e.opts.progress(e.result.sim_time, e.end);

  // Metrics: nodes' own, then the engine's.
  std::map<std::string, std::string> owner;
  std::uint64_t faults = 0;
  for (auto& rt : e.nodes) {
    for (const auto& [k, v] : rt->metrics) {
      if (const auto it = owner.find(k); it != owner.end()) {
        e.result.metric_conflicts.push_back("metric '" + k + "' set by both '" + it->second +
                                            "' and '" + rt->name + "'");
        continue;
      }
      owner[k] = rt->name;
      e.result.metrics[k] = v;
    }
    faults += rt->stats.faults;
    if (rt->stats.faults)
      e.result.metrics["engine.faults." + rt->name] = static_cast<double>(rt->stats.faults);
    if (rt->stats.overruns)
      e.result.metrics["engine.overruns." + rt->name] = static_cast<double>(rt->stats.overruns);
    if (e.realtime)
      e.result.metrics["engine.deadline_misses." + rt->name] =
          static_cast<double>(rt->stats.deadline_misses);
    e.result.nodes.push_back(rt->stats);
  }
  e.result.metrics["engine.faults"] = static_cast<double>(faults);
  e.result.metrics["engine.sim_time"] = e.result.sim_time.seconds();
  e.result.metrics["engine.ended_early"] = e.result.ended_early ? 1.0 : 0.0;
  return e.result;
}

}  // namespace amflow
