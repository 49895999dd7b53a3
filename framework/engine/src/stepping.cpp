// Stepping code both executors share: running one step, settling its
// faults and refused messages, the tick's bookkeeping.
#include <cstdio>

#include "engine_internal.hpp"

namespace amflow {

void fault(Engine::Impl& e, NodeRuntime& rt, Time t, const std::string& what) {
  rt.count_fault();
  rt.log().write(LogLevel::kError,
                 "fault (policy " + std::string(to_string(rt.policy())) + "): " + what);
  switch (rt.policy()) {
    case FaultPolicy::kStop:
      if (!e.stop) {
        e.stop = true;
        e.result.status = RunStatus::kFaulted;
        e.result.message = "node '" + rt.name() + "' (" + rt.resolved().config->type +
                           ") failed at t = " + std::to_string(t.seconds()) + " s: " + what;
      }
      break;
    case FaultPolicy::kHoldLast:
      break;
    case FaultPolicy::kDisable:
      rt.disable(/*record=*/true);
      break;
  }
}

template <bool kOverrun>
bool NodeRuntime::step_impl(Time t, std::string& error, double sleep_s) {
  loop_.now = t;
  // Reading the cycle counter costs ~17 ns in a VM: more than a trivial
  // node's step. Nodes time every step when their steps are long (the
  // first 16 decide: mean above ~1 us) or in realtime mode, else one step
  // in 16; exec time is extrapolated, the max is over the timed steps.
  const bool timed = kOverrun || timing_.every_step || (stats_.steps & 15u) == 0;
  const std::uint64_t c0 = timed ? cycles() : 0;
  try {
    node_->step(t);
    // A realtime overrun fault: the step really takes that much longer.
    if constexpr (kOverrun) std::this_thread::sleep_for(std::chrono::duration<double>(sleep_s));
  } catch (const std::exception& ex) {
    error = std::string("step threw: ") + ex.what();
    ++stats_.steps;
    return false;
  } catch (...) {
    error = "step threw a non-standard exception";
    ++stats_.steps;
    return false;
  }
  if (timed) {
    const std::uint64_t dc = cycles() - c0;
    timing_.cycles += dc;
    ++timing_.steps;
    timing_.max_cycles = std::max(timing_.max_cycles, dc);
    if (timing_.steps == 2 && !timing_.every_step)
      timing_.every_step = timing_.cycles / timing_.steps > 3000;  // ~1 us at 3 GHz
  }
  ++stats_.steps;
  return true;
}

// Two instances, so that the step path of nodes without faults is the one
// it always was.
bool NodeRuntime::step(Time t, std::string& error) { return step_impl<false>(t, error, 0.0); }
bool NodeRuntime::step(Time t, std::string& error, double sleep_s) {
  return sleep_s > 0 ? step_impl<true>(t, error, sleep_s) : step_impl<false>(t, error, 0.0);
}

bool settle_step(Engine::Impl& e, NodeRuntime& rt, Time t, const std::string* error) {
  bool ok = error == nullptr;
  if (!ok) fault(e, rt, t, *error);
  for (std::size_t i = 0; i < rt.num_outputs(); ++i) {
    if (!rt.output_rejected(i)) [[likely]]
      continue;
    const OutputPortImpl& out = rt.output(i);
    if (ok)
      fault(e, rt, t,
            "published a non-finite value on output '" + out.name() + "' (" +
                std::string(out.type().name) + ", field '" + std::string(out.rejected_field()) +
                "' component " + std::to_string(out.rejected_index()) +
                "); the message was not delivered");
    ok = false;
  }
  rt.mark_inputs_seen();
  return ok;
}

Time first_activation(const Engine::Impl& e) {
  Time t{INT64_MAX};
  for (const NodeRuntime* rt : e.order)
    if (rt->periodic()) t = std::min(t, rt->next());
  return t;
}

bool interrupted(Engine::Impl& e, std::uint64_t tick, Time t) {
  if ((tick & 15u) == 0 && e.opts.checkpoint) [[unlikely]] {
    const auto now = std::chrono::steady_clock::now();
    if (now >= e.next_checkpoint) {
      e.result.sim_time = t;
      e.opts.checkpoint(snapshot_run_record(e));
      e.next_checkpoint = std::chrono::steady_clock::now() +
                          std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                              std::chrono::duration<double>(e.opts.checkpoint_period));
    }
  }
  if ((tick & 255u) != 0 || !e.opts.interrupted || !e.opts.interrupted()) return false;
  e.result.status = RunStatus::kInterrupted;
  e.result.message = "interrupted at t = " + std::to_string(t.seconds()) + " s";
  return true;
}

bool end_requested_at(Engine::Impl& e, Time t) {
  if (!e.end_requested.load() || e.stop) return false;
  std::lock_guard lock(e.end_mutex);
  char when[32];
  std::snprintf(when, sizeof when, "%.3f", t.seconds());
  e.result.message = std::string("ended at t = ") + when + " s by " + e.end_reason;
  e.result.ended_early = true;
  return true;
}

}  // namespace amflow
