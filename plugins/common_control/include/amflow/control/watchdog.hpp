#pragma once
/// @file
/// A watchdog over one input stream: is its newest *good* sample too old?

#include <cstdint>

#include "amflow/time.hpp"

namespace amflow::control {

/// Watches one input (state estimate, EE plan, joint states). A sample is
/// *good* when it is finite and trusted (for a BaseState: not flagged
/// kUnreliable); the watchdog is *active* when the newest good sample is
/// older than `timeout` (by its stamp, so a frozen or delayed stream counts
/// as stale too), or when update() is told to force it. It is not armed
/// before its first good sample: what a controller does before its inputs
/// ever arrived is its start-up logic, not a fault.
/// Counts the entries (events) and the time spent active (seconds).
/// @note real-time safe (no allocation).
class Watchdog {
 public:
  /// timeout: s, > 0.
  explicit Watchdog(double timeout = 0.1) : timeout_(Time::from_seconds(timeout)) {}

  /// Shows the watchdog the stream's latest sample. Calling it again with the
  /// same sample is harmless (only stamps move it).
  void observe(Time stamp, bool good);
  /// Advances to `now` (monotonic); `force`: the condition holds whatever the
  /// age (e.g. the plan's samples are exhausted). Returns active().
  bool update(Time now, bool force = false);

  bool armed() const { return armed_; }
  bool active() const { return active_; }
  /// The last update() switched it on / off.
  bool entered() const { return entered_; }
  bool exited() const { return exited_; }
  /// Some sample (good or not) is younger than the timeout at the last update.
  bool receiving() const { return receiving_; }
  /// Age of the newest good sample at the last update, s (0 before it is armed).
  double age() const { return age_; }
  std::int64_t events() const { return events_; }
  double seconds() const { return seconds_; }
  double timeout() const { return timeout_.seconds(); }

 private:
  Time timeout_;
  Time last_good_, last_any_, last_update_;
  bool armed_ = false, any_ = false, active_ = false, entered_ = false, exited_ = false;
  bool receiving_ = false, updated_ = false;
  double age_ = 0.0, seconds_ = 0.0;
  std::int64_t events_ = 0;
};

}  // namespace amflow::control
