#pragma once
/// @file
/// A linear cross-fade between two commands, so that a switch of control law
/// (MPC <-> fallback, normal <-> guard reaction) is never a step.

#include <algorithm>

namespace amflow::control {

/// Weight w in [0, 1] of command b in (1 - w) a + w b, ramped toward its
/// goal (0 or 1) at 1/time per second; time 0 switches at once.
/// @note real-time safe.
class Blend {
 public:
  explicit Blend(double time = 0.3) : time_(std::max(time, 0.0)) {}
  /// Moves the weight toward 1 (toward_b) or 0 over dt seconds.
  void update(bool toward_b, double dt) {
    const double goal = toward_b ? 1.0 : 0.0;
    if (time_ <= 0.0) {
      w_ = goal;
      return;
    }
    const double step = std::max(dt, 0.0) / time_;
    w_ = goal > w_ ? std::min(goal, w_ + step) : std::max(goal, w_ - step);
  }
  void set(double w) { w_ = std::clamp(w, 0.0, 1.0); }
  double weight() const { return w_; }
  /// (1 - w) a + w b.
  template <class T>
  T mix(const T& a, const T& b) const {
    return (1.0 - w_) * a + w_ * b;
  }

 private:
  double time_;
  double w_ = 0.0;
};

}  // namespace amflow::control
