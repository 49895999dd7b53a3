#pragma once
/// @file
/// A shock (spike) gate for IMU samples. A single sample whose angular
/// velocity or specific force jumps from the last accepted sample by more
/// than a physical vehicle can change in one sample period (a loose
/// connector, an electrical glitch, a sensor's saturation recovery) is not
/// integrated: its values are replaced by the last accepted sample's (a
/// zero-order hold over one period), so one 20 rad/s spike costs nothing
/// instead of a 0.1 rad attitude error at 200 Hz. A jump that persists for
/// more than `max_held` consecutive samples is real (a hard contact, a step
/// in the motion) and is accepted from then on; after a gap in the stream
/// the next sample is accepted as it is.

#include <cstdint>

#include "amflow/lio/imu_propagation.hpp"

namespace amflow::lio {

struct ImuGateOptions {
  bool enabled = true;
  double max_gyro_jump = 3.0;    ///< rad/s between consecutive samples
  double max_accel_jump = 15.0;  ///< m/s^2 between consecutive samples
  int max_held = 3;              ///< consecutive outliers held before the jump is believed
  double reset_gap = 0.05;       ///< s; after a longer gap the next sample is accepted
};

class ImuGate {
 public:
  explicit ImuGate(const ImuGateOptions& o = {});
  /// Returns the sample to integrate: `s` itself, or (for a shock) `s` with
  /// the last accepted sample's gyro and accel. Non-finite samples are the
  /// caller's to drop before.
  ImuSample filter(const ImuSample& s);
  std::uint64_t rejected() const { return rejected_; }
  std::uint64_t believed_jumps() const { return believed_; }

 private:
  ImuGateOptions o_;
  ImuSample last_{};
  bool have_ = false;
  int held_ = 0;
  std::uint64_t rejected_ = 0, believed_ = 0;
};

}  // namespace amflow::lio
