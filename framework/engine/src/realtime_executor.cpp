// The realtime executor: ticks wait for their wall-clock time; each
// asynchronous node steps on a worker thread of its own, and its outputs
// are delivered when the main loop finds the step done.
#include "engine_internal.hpp"

namespace amflow {

namespace {

class RealtimeExecutor {
 public:
  explicit RealtimeExecutor(Engine::Impl& e) : e_(e) {}

  void run() {
    for (auto& rt : e_.nodes)
      if (rt->async) start_worker(*rt);
    loop();
    // The steps handed over last (the run's final tick hands them and ends
    // without waiting): each worker finishes its job before it quits, and
    // the steps are settled here, so that their outputs reach the inputs
    // and sinks and their faults count.
    stop_workers(e_);
    poll_workers();
  }

  // run_tick's executor interface.
  void activate(NodeRuntime& rt, Time t) {
    if (rt.async) {
      hand_to_worker(rt, t);
      return;
    }
    if (!rt.ages.empty()) measure_ages(rt, [this] { return since_start(); });
    std::string error;
    bool threw;
    if (rt.node_faults.empty()) [[likely]] {
      threw = !step_node(rt, t, error);
    } else {
      // Node faults: an injected throw replaces the step, an overrun
      // really sleeps inside it.
      const StepFault sf = e_.decide_node_faults(rt, t);
      if (sf.thrown) {
        rt.now = t;  // the fault's log line carries the step's time
        error = sf.error;
        ++rt.stats.steps;
        threw = true;
      } else {
        threw = !step_node(rt, t, error, sf.overrun);
      }
    }
    finish(rt, t, threw ? &error : nullptr);
  }
  void after_periodic(NodeRuntime& rt) {
    if (!rt.async && std::chrono::steady_clock::now() > wall_time(rt.next))
      ++rt.stats.deadline_misses;
  }

 private:
  std::chrono::steady_clock::time_point wall_time(Time t) const {
    return e_.wall_start + std::chrono::nanoseconds(t.ns);
  }
  /// The wall time since the run started, in ns: a step's actual start on
  /// the clock its (scheduled) time is paced to.
  std::int64_t since_start() const {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() -
                                                                e_.wall_start)
        .count();
  }

  void loop() {
    ProgressReport progress(e_);
    Time t = first_activation(e_);
    for (std::uint64_t tick = 0; !e_.stop; ++tick) {
      if (!e_.delayed.empty()) t = std::min(t, e_.next_delayed());  // delay faults
      if (t >= e_.end) break;
      if (interrupted(e_, tick, t)) break;
      std::this_thread::sleep_until(wall_time(t));
      poll_workers();
      e_.result.sim_time = t;
      if (!e_.delayed.empty()) e_.deliver_delayed(t);
      const Time next = run_tick(e_, t, *this);
      progress.at(e_, t);
      if (end_requested_at(e_, t)) return;
      t = next;
    }
    if (e_.result.status == RunStatus::kCompleted) e_.result.sim_time = e_.end;
  }

  void finish(NodeRuntime& rt, Time t, const std::string* error) {
    const bool ok = settle_step(e_, rt, t, error);
    if (rt.deferred) flush_outputs(rt, ok);
  }

  /// Starts an asynchronous node's step on its worker, unless the previous
  /// one is still running (an overrun).
  void hand_to_worker(NodeRuntime& rt, Time t) {
    if (t < rt.busy_until || rt.job) {
      count_overrun(rt);
      return;
    }
    rt.busy_until = t + rt.latency;
    note_step_started(rt);
    // Node faults are decided here, on the main thread, for determinism
    // of the fault's stream and for its events; the worker carries them out.
    StepFault sf;
    if (!rt.node_faults.empty()) [[unlikely]]
      sf = e_.decide_node_faults(rt, t);
    {
      std::lock_guard lock(rt.m);
      rt.job = true;
      rt.job_done = false;
      rt.job_time = t;
      rt.job_fault = std::move(sf);
    }
    rt.cv.notify_one();
  }

  void start_worker(NodeRuntime& rt) {
    rt.worker = std::thread([&rt, wall_start = e_.wall_start] {
      std::unique_lock lock(rt.m);
      while (true) {
        rt.cv.wait(lock, [&] { return rt.quit || (rt.job && !rt.job_done); });
        if (!rt.job || rt.job_done) return;  // quit, and no step handed over
        const Time t = rt.job_time;
        const StepFault sf = rt.job_fault;
        lock.unlock();
        rt.now = t;
        // The ages of what this step sees, at its actual start on the worker.
        if (!rt.ages.empty())
          measure_ages(rt, [wall_start] {
            return std::chrono::duration_cast<std::chrono::nanoseconds>(
                       std::chrono::steady_clock::now() - wall_start)
                .count();
          });
        std::string error;
        const auto w0 = std::chrono::steady_clock::now();
        try {
          if (sf.thrown) throw std::runtime_error(sf.error);
          rt.node->step(t);
          if (sf.overrun > 0)
            std::this_thread::sleep_for(std::chrono::duration<double>(sf.overrun));
        } catch (const std::runtime_error& e) {
          error = sf.thrown ? sf.error : std::string("step threw: ") + e.what();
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

  /// Settles the steps the workers have finished (also once they are joined).
  void poll_workers() {
    for (auto& p : e_.nodes) {
      NodeRuntime& rt = *p;
      if (!rt.async) continue;
      std::unique_lock lock(rt.m);
      if (!rt.job || !rt.job_done) continue;
      rt.job = false;
      const std::string error = rt.job_error;
      const Time t = rt.job_time;
      lock.unlock();
      ++rt.stats.steps;
      finish(rt, t, error.empty() ? nullptr : &error);
    }
  }

  Engine::Impl& e_;
};

}  // namespace

void run_realtime(Engine::Impl& e) { RealtimeExecutor(e).run(); }

void stop_workers(Engine::Impl& e) {
  for (auto& p : e.nodes) {
    if (!p->worker.joinable()) continue;
    {
      std::lock_guard lock(p->m);
      p->quit = true;
    }
    p->cv.notify_one();
    p->worker.join();
  }
}

}  // namespace amflow
