// Fault injection at run time: the faults' state and events, the injectors
// spliced into the wiring for edge faults, the delayed-delivery queue both
// executors drain, and the decisions of node faults. Every decision is taken
// on the main thread at the engine's current time (the tick's sim time),
// from the fault's own random stream: the same seed gives the same events.
#include <algorithm>
#include <cstdio>

#include "amflow/framework/fault_values.hpp"
#include "engine_internal.hpp"

namespace amflow {

namespace {

constexpr std::uint64_t kEventsPerSecond = 100;

std::string seconds(double s) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", s);
  return b;
}

bool continuous(const FaultConfig& c) { return c.has_window && c.rate == 0.0; }

}  // namespace

// ------------------------------------------------------------ FaultRuntime

bool FaultRuntime::decide(Engine::Impl& e, Time now) {
  const double t = now.seconds();
  const bool in = !cfg->has_window || (t >= cfg->start && t < cfg->end);
  if (continuous(*cfg)) {
    // A continuous fault reports its window's edges, not every message.
    if (in && !begun) {
      begun = true;
      event(e, Time::from_seconds(cfg->start), "begin");
    }
    if (!in && begun && !ended) {
      ended = true;
      event(e, Time::from_seconds(cfg->end), "end (" + std::to_string(applied) + " affected)");
    }
    return in;
  }
  if (!in) return false;
  return rng.uniform() < cfg->rate;
}

void FaultRuntime::event(Engine::Impl& e, Time t, const std::string& action) {
  if (!e.opts.fault_event) return;
  // A fault on a fast edge (a 1 kHz IMU) would report every message: past
  // kEventsPerSecond in one sim second the rest are counted, and reported
  // as one summary when the next second starts.
  const std::int64_t sec = t.ns / 1'000'000'000;
  if (sec != event_second) {
    if (suppressed)
      e.opts.fault_event({Time{event_second * 1'000'000'000 + 999'999'999}, cfg->name, target,
                          "suppressed " + std::to_string(suppressed) + " events"});
    event_second = sec;
    events_this_second = 0;
    suppressed = 0;
  }
  const bool edge = action == "begin" || action.rfind("end", 0) == 0;
  if (!edge && ++events_this_second > kEventsPerSecond) {
    ++suppressed;
    return;
  }
  e.opts.fault_event({t, cfg->name, target, action});
}

void FaultRuntime::finish(Engine::Impl& e, Time end) {
  if (continuous(*cfg) && begun && !ended) {
    ended = true;
    event(e, std::min(end, Time::from_seconds(cfg->end)),
          "end (" + std::to_string(applied) + " affected)");
  }
  if (suppressed && e.opts.fault_event) {
    e.opts.fault_event(
        {end, cfg->name, target, "suppressed " + std::to_string(suppressed) + " events"});
    suppressed = 0;
  }
}

// ------------------------------------------------------------ injector

FaultInjector::FaultInjector(Engine::Impl& e, FaultRuntime& f, const MessageType& type,
                             std::vector<InputPortImpl*> next)
    : InputPortImpl("fault:" + f.cfg->name, type, InputOptions{false, false, 0}),
      e_(e),
      f_(f),
      next_(std::move(next)) {}

void FaultInjector::deliver(std::shared_ptr<const void>&& msg) {
  const FaultConfig& c = *f_.cfg;
  const Time now = e_.result.sim_time;  // the tick being run
  if (!f_.decide(e_, now)) {
    // A delay keeps the order: a message behind a delayed one waits for it.
    if (c.kind == FaultKind::kDelay && queued_until_ > now) {
      e_.schedule_delivery(queued_until_, this, std::move(msg));
      return;
    }
    if (c.kind == FaultKind::kFreeze) last_good_ = msg;
    forward(msg);
    return;
  }
  ++f_.applied;
  const bool per_message = !continuous(c);
  switch (c.kind) {
    case FaultKind::kDrop:
      if (per_message) f_.event(e_, now, "drop");
      return;
    case FaultKind::kDelay: {
      const Time due = std::max(now + Time::from_seconds(c.delay), queued_until_);
      queued_until_ = due;
      e_.schedule_delivery(due, this, std::move(msg));
      if (per_message) f_.event(e_, now, "delay " + seconds(c.delay));
      return;
    }
    case FaultKind::kFreeze: {
      if (!last_good_) {
        // Nothing was delivered before the fault began: nothing to repeat.
        if (per_message) f_.event(e_, now, "freeze (nothing to repeat: dropped)");
        return;
      }
      if (c.restamp)
        forward(detail::restamped(type(), last_good_.get(), type().stamp(msg.get())));
      else
        forward(last_good_);
      if (per_message) f_.event(e_, now, "freeze");
      return;
    }
    default: {
      std::string action;
      const auto copy = detail::apply_value_fault(c, type(), msg.get(), f_.value_rng, action);
      forward(copy);
      if (per_message) f_.event(e_, now, action);
      return;
    }
  }
}

// ------------------------------------------------------------ the engine's side

void Engine::Impl::build_faults(std::vector<InputPortImpl*>& entry) {
  for (const auto& rf : graph.faults) {
    auto f = std::make_unique<FaultRuntime>();
    f->res = &rf;
    f->cfg = rf.config;
    f->target = rf.config->node + (rf.config->port.empty() ? "" : "." + rf.config->port);
    const std::uint64_t seed = graph.pipeline->clock.seed;
    f->rng = Rng(Rng::derive_seed(seed, "faults." + rf.config->name + ".decisions"));
    f->value_rng = Rng(Rng::derive_seed(seed, "faults." + rf.config->name + ".values"));
    // A node fault; an overrun's outputs appear late: they are held until then.
    if (rf.edges.empty())
      nodes[rf.node]->add_node_fault(f.get(), rf.config->kind == FaultKind::kOverrun);
    faults.push_back(std::move(f));
  }
  // Splice the injectors, innermost first: input faults (one edge each),
  // then output faults around them, each in reverse order so that the
  // first listed acts first. An output fault's injector serves every
  // consumer (one decision per message for all); an input fault's only its
  // own edge, so it never wraps a shared one.
  for (const bool output_pass : {false, true})
    for (std::size_t i = faults.size(); i-- > 0;) {
      FaultRuntime& f = *faults[i];
      const ResolvedFault& rf = *f.res;
      if (rf.edges.empty() || (rf.config->target == FaultConfig::Target::kOutput) != output_pass)
        continue;
      std::vector<InputPortImpl*> next;
      for (int e : rf.edges)
        if (std::find(next.begin(), next.end(), entry[e]) == next.end()) next.push_back(entry[e]);
      injectors.push_back(std::make_unique<FaultInjector>(*this, f, *rf.type, std::move(next)));
      for (int e : rf.edges) entry[e] = injectors.back().get();
    }
  delayed.reserve(64);
}

void Engine::Impl::schedule_delivery(Time due, FaultInjector* via,
                                     std::shared_ptr<const void> msg) {
  DelayedDelivery d{due, delayed_seq++, via, std::move(msg)};
  const auto pos = std::upper_bound(delayed.begin(), delayed.end(), d,
                                    [](const DelayedDelivery& a, const DelayedDelivery& b) {
                                      return a.due != b.due ? a.due < b.due : a.seq < b.seq;
                                    });
  delayed.insert(pos, std::move(d));
}

void Engine::Impl::deliver_delayed(Time t) {
  // A delivery may queue another (a chain of delays): take the due ones out
  // before delivering.
  std::size_t n = 0;
  while (n < delayed.size() && delayed[n].due <= t) ++n;
  if (n == 0) return;
  std::vector<DelayedDelivery> due(std::make_move_iterator(delayed.begin()),
                                   std::make_move_iterator(delayed.begin() + std::ptrdiff_t(n)));
  delayed.erase(delayed.begin(), delayed.begin() + std::ptrdiff_t(n));
  for (auto& d : due) d.via->forward(d.msg);
}

StepFault Engine::Impl::decide_node_faults(NodeRuntime& rt, Time t) {
  StepFault s;
  for (FaultRuntime* f : rt.node_faults()) {
    if (!f->decide(*this, t)) continue;
    ++f->applied;
    const bool per_step = !continuous(*f->cfg);
    if (f->cfg->kind == FaultKind::kThrow) {
      if (!s.thrown) {
        s.thrown = true;
        s.error = "step threw: injected fault '" + f->cfg->name + "' (kind throw)";
      }
      if (per_step) f->event(*this, t, "throw");
    } else {
      s.overrun += f->cfg->duration;
      if (per_step) f->event(*this, t, "overrun " + seconds(f->cfg->duration));
    }
  }
  return s;
}

void Engine::Impl::finish_faults() {
  for (auto& f : faults) {
    f->finish(*this, result.sim_time);
    result.metrics["faults." + f->cfg->name + ".applied"] = static_cast<double>(f->applied);
  }
}

}  // namespace amflow
