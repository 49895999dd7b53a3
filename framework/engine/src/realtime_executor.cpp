// The realtime executor: ticks wait for their wall-clock time; each
// asynchronous node steps on a worker thread of its own, and its outputs
// are delivered when the main loop finds the step done.
#include "engine_internal.hpp"

namespace amflow {

namespace {

/// The worker thread of an asynchronous node and the step it was handed:
/// the main loop hands a step over (job), the worker runs it and says so
/// (job_done, with its error and wall time), the main loop settles it.
struct Worker {
  std::thread thread;
  std::mutex m;
  std::condition_variable cv;
  bool job = false, job_done = false, quit = false;
  Time job_time;
  StepFault job_fault;
  std::string job_error;
  double job_seconds = 0.0;
};

class RealtimeExecutor {
 public:
  explicit RealtimeExecutor(Engine::Impl& e) : e_(e), workers_(e.nodes.size()) {}
  // Also when the run throws: no worker outlives the executor.
  ~RealtimeExecutor() { stop_workers(); }

  void run() {
    for (auto& rt : e_.nodes)
      if (rt->async()) start_worker(*rt);
    loop();
    // The steps handed over last (the run's final tick hands them and ends
    // without waiting): each worker finishes its job before it quits, and
    // the steps are settled here, so that their outputs reach the inputs
    // and sinks and their faults count.
    stop_workers();
    poll_workers();
  }

  // run_tick's executor interface.
  void activate(NodeRuntime& rt, Time t) {
    if (rt.async()) {
      hand_to_worker(rt, t);
      return;
    }
    if (rt.measures_ages()) rt.measure_ages([this] { return since_start(); });
    std::string error;
    bool threw;
    if (!rt.has_node_faults()) [[likely]] {
      threw = !rt.step(t, error);
    } else {
      // Node faults: an injected throw replaces the step, an overrun
      // really sleeps inside it.
      const StepFault sf = e_.decide_node_faults(rt, t);
      if (sf.thrown) {
        rt.count_replaced_step(t);
        error = sf.error;
        threw = true;
      } else {
        threw = !rt.step(t, error, sf.overrun);
      }
    }
    finish(rt, t, threw ? &error : nullptr);
  }
  void after_periodic(NodeRuntime& rt) {
    if (!rt.async() && std::chrono::steady_clock::now() > wall_time(rt.next()))
      rt.count_deadline_miss();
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
    if (rt.deferred()) rt.flush_outputs(ok);
  }

  /// Starts an asynchronous node's step on its worker, unless the previous
  /// one is still running (an overrun).
  void hand_to_worker(NodeRuntime& rt, Time t) {
    Worker& w = *workers_[rt.index()];
    if (rt.busy_at(t) || w.job) {
      rt.count_overrun();
      return;
    }
    rt.set_busy_until(t + rt.latency());
    rt.note_step_started();
    // Node faults are decided here, on the main thread, for determinism
    // of the fault's stream and for its events; the worker carries them out.
    StepFault sf;
    if (rt.has_node_faults()) [[unlikely]]
      sf = e_.decide_node_faults(rt, t);
    {
      std::lock_guard lock(w.m);
      w.job = true;
      w.job_done = false;
      w.job_time = t;
      w.job_fault = std::move(sf);
    }
    w.cv.notify_one();
  }

  /// One step on the worker's thread: the node's own step(), or what its
  /// node faults make of it. Returns its error ("" if none).
  static std::string run_job(NodeRuntime& rt, Time t, const StepFault& sf) {
    try {
      if (sf.thrown) throw std::runtime_error(sf.error);
      rt.node().step(t);
      if (sf.overrun > 0) std::this_thread::sleep_for(std::chrono::duration<double>(sf.overrun));
    } catch (const std::runtime_error& e) {
      return sf.thrown ? sf.error : std::string("step threw: ") + e.what();
    } catch (const std::exception& e) {
      return std::string("step threw: ") + e.what();
    } catch (...) {
      return "step threw a non-standard exception";
    }
    return {};
  }

  void start_worker(NodeRuntime& rt) {
    workers_[rt.index()] = std::make_unique<Worker>();
    Worker& w = *workers_[rt.index()];
    w.thread = std::thread([&rt, &w, wall_start = e_.wall_start] {
      std::unique_lock lock(w.m);
      while (true) {
        w.cv.wait(lock, [&] { return w.quit || (w.job && !w.job_done); });
        if (!w.job || w.job_done) return;  // quit, and no step handed over
        const Time t = w.job_time;
        const StepFault sf = w.job_fault;
        lock.unlock();
        rt.set_now(t);
        // The ages of what this step sees, at its actual start on the worker.
        if (rt.measures_ages())
          rt.measure_ages([wall_start] {
            return std::chrono::duration_cast<std::chrono::nanoseconds>(
                       std::chrono::steady_clock::now() - wall_start)
                .count();
          });
        const auto w0 = std::chrono::steady_clock::now();
        std::string error = run_job(rt, t, sf);
        const double dt =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
        lock.lock();
        w.job_seconds = dt;
        w.job_error = std::move(error);
        w.job_done = true;
      }
    });
  }

  /// Settles the steps the workers have finished (also once they are joined).
  void poll_workers() {
    for (auto& p : e_.nodes) {
      NodeRuntime& rt = *p;
      if (!rt.async()) continue;
      Worker& w = *workers_[rt.index()];
      std::unique_lock lock(w.m);
      if (!w.job || !w.job_done) continue;
      w.job = false;
      const std::string error = w.job_error;
      const Time t = w.job_time;
      const double seconds = w.job_seconds;
      lock.unlock();
      rt.count_worker_step(seconds);
      finish(rt, t, error.empty() ? nullptr : &error);
    }
  }

  /// Ends and joins the worker threads.
  void stop_workers() {
    for (auto& w : workers_) {
      if (!w || !w->thread.joinable()) continue;
      {
        std::lock_guard lock(w->m);
        w->quit = true;
      }
      w->cv.notify_one();
      w->thread.join();
    }
  }

  Engine::Impl& e_;
  std::vector<std::unique_ptr<Worker>> workers_;  // by node index; null if not asynchronous
};

}  // namespace

void run_realtime(Engine::Impl& e) { RealtimeExecutor(e).run(); }

}  // namespace amflow
