#pragma once
/// @file
/// Time points and durations: signed 64-bit nanoseconds, one type for both.

#include <cmath>
#include <compare>
#include <cstdint>

namespace amflow {

/// A time point or a duration in integer nanoseconds.
///
/// In `sim` mode time starts at 0 at the first tick and is exact (no floating
/// drift in the schedule); in `realtime` mode it is the time since the run
/// started, measured on a monotonic clock. Messages carry a `Time stamp`: the
/// instant the data refers to (sample time), not the instant it was sent.
struct Time {
  std::int64_t ns = 0;

  /// Builds a time from seconds, rounded to the nearest nanosecond.
  static constexpr Time from_seconds(double s) {
    return Time{static_cast<std::int64_t>(s * 1e9 + (s >= 0 ? 0.5 : -0.5))};
  }
  static constexpr Time from_nanoseconds(std::int64_t n) { return Time{n}; }
  /// Seconds as a double (exact to ~0.1 us over 10^9 s).
  constexpr double seconds() const { return static_cast<double>(ns) * 1e-9; }

  constexpr auto operator<=>(const Time&) const = default;
  constexpr Time operator+(Time o) const { return Time{ns + o.ns}; }
  constexpr Time operator-(Time o) const { return Time{ns - o.ns}; }
  constexpr Time& operator+=(Time o) {
    ns += o.ns;
    return *this;
  }
  constexpr Time& operator-=(Time o) {
    ns -= o.ns;
    return *this;
  }
};

/// Period in nanoseconds of the k-th activation of a rate in Hz: activations
/// happen at floor(k * 1e9 / rate) so that rates with non-integer periods
/// (30 Hz) keep an exact long-run frequency.
inline Time activation_time(std::int64_t k, double rate_hz) {
  return Time{static_cast<std::int64_t>(std::floor(static_cast<double>(k) * 1e9 / rate_hz))};
}

}  // namespace amflow
