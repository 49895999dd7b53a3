// The deterministic sim-time executor: ticks jump from one activation time
// to the next, as fast as the nodes compute. An asynchronous node's outputs
// appear `latency` after the step's time (a release queue), whatever its
// step really took: the run is a function of the pipeline and the seed.
#include "engine_internal.hpp"

namespace amflow {

namespace {

/// A held message of an asynchronous node, due at `t`.
struct Release {
  Time t;
  std::uint64_t seq;  ///< order among releases due at the same time
  OutputPortImpl* out;
  std::shared_ptr<const void> msg;
};

class SimExecutor {
 public:
  explicit SimExecutor(Engine::Impl& e) : e_(e) {
    scratch_.reserve(64);
    releases_.reserve(64);
  }

  void run() {
    ProgressReport progress(e_);
    Time t = first_activation(e_);
    for (std::uint64_t tick = 0; !e_.stop; ++tick) {
      if (!releases_.empty()) t = std::min(t, releases_.front().t);
      if (!e_.delayed.empty()) t = std::min(t, e_.next_delayed());  // delay faults
      if (t >= e_.end) break;
      if (interrupted(e_, tick, t)) break;
      e_.result.sim_time = t;
      release_due(t);
      if (!e_.delayed.empty()) e_.deliver_delayed(t);
      const Time next = run_tick(e_, t, *this);
      progress.at(e_, t);
      if (end_requested_at(e_, t)) return;
      t = next;
    }
    if (e_.result.status == RunStatus::kCompleted) e_.result.sim_time = e_.end;
  }

  // run_tick's executor interface.
  void activate(NodeRuntime& rt, Time t) {
    if (rt.has_node_faults()) [[unlikely]]
      return activate_faulted(rt, t);
    if (rt.async()) {
      if (rt.busy_at(t)) {
        rt.count_overrun();
        return;
      }
      rt.set_busy_until(t + rt.latency());
      rt.note_step_started();
    }
    std::string error;
    const bool threw = !rt.step(t, error);
    finish(rt, t, threw ? &error : nullptr);
  }
  void after_periodic(NodeRuntime&) {}

 private:
  /// A node with node faults: an injected throw replaces the step; an
  /// overrun keeps the node busy `duration` longer (activations meanwhile
  /// are overruns, as for an asynchronous node) and its outputs late.
  [[gnu::noinline]] void activate_faulted(NodeRuntime& rt, Time t) {
    if (rt.busy_at(t)) {
      rt.count_overrun();
      return;
    }
    const StepFault sf = e_.decide_node_faults(rt, t);
    const Time extra = Time::from_seconds(sf.overrun);
    rt.set_busy_until(t + rt.latency() + extra);
    rt.note_step_started();
    std::string error;
    bool threw = true;
    if (sf.thrown) {
      rt.count_replaced_step(t);
      error = sf.error;
    } else {
      threw = !rt.step(t, error);
    }
    const bool ok = settle_step(e_, rt, t, threw ? &error : nullptr);
    if (!rt.deferred()) return;
    if (rt.async() || extra.ns > 0)
      hold_until(rt, t + rt.latency() + extra, ok);
    else
      rt.flush_outputs(ok);
  }

  void finish(NodeRuntime& rt, Time t, const std::string* error) {
    const bool ok = settle_step(e_, rt, t, error);
    if (!rt.deferred()) return;
    if (rt.async())
      hold_until(rt, t + rt.latency(), ok);
    else
      rt.flush_outputs(ok);
  }

  /// Modelled latency: the outputs appear at `due` (the step's time plus
  /// the node's latency and any overrun).
  void hold_until(NodeRuntime& rt, Time due, bool ok) {
    for (std::size_t i = 0; i < rt.num_outputs(); ++i) {
      OutputPortImpl& out = rt.output(i);
      scratch_.clear();
      out.take_pending(scratch_);
      if (!ok) continue;
      for (auto& m : scratch_) {
        Release r{due, release_seq_++, &out, std::move(m)};
        const auto pos = std::upper_bound(releases_.begin(), releases_.end(), r,
                                          [](const Release& a, const Release& b) {
                                            return a.t != b.t ? a.t < b.t : a.seq < b.seq;
                                          });
        releases_.insert(pos, std::move(r));
      }
    }
    scratch_.clear();
  }

  void release_due(Time t) {
    std::size_t n = 0;
    while (n < releases_.size() && releases_[n].t <= t) {
      releases_[n].out->deliver_now(releases_[n].msg);
      ++n;
    }
    if (n) releases_.erase(releases_.begin(), releases_.begin() + static_cast<std::ptrdiff_t>(n));
  }

  Engine::Impl& e_;
  std::vector<Release> releases_;  // sorted by (t, seq)
  std::uint64_t release_seq_ = 0;
  std::vector<std::shared_ptr<const void>> scratch_;
};

}  // namespace

void run_sim(Engine::Impl& e) { SimExecutor(e).run(); }

}  // namespace amflow
